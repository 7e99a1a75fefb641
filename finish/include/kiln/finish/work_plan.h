// SPDX-License-Identifier: Apache-2.0
// The finish job's work: a list of items, one per dump step and view (or
// per lon/lat band with its two polar caps, assembled into a sphere), each
// with an estimated cost, split into equal-cost shares for MPI ranks and
// Slurm array tasks.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "kiln/core/view.h"
#include "kiln/finish/finish_options.h"
#include "kiln/finish/sphere.h"
#include "kiln/finish/step_check.h"

namespace kiln::finish {

// One unit of finish work: all its layers, tiles and windows are written,
// or none is (docs/RELIABILITY.md).
struct WorkItem {
  std::uint64_t dump = 0;
  std::vector<View> views;                  // one view, or band + north + south
  std::optional<SphereGroup> sphere;        // set: the three views are assembled into sphere->sphere
  std::vector<std::uint32_t> layers;        // the view's layers, 0 .. layerCount - 1
  std::vector<std::filesystem::path> files; // the step's dump files
  std::uint64_t storedBytes = 0;            // of these views' partial records
  double cost = 0;                          // estimated seconds
  std::string problem;                      // set: the item fails with this message

  bool layered() const { return layers.size() > 1; }
};

// Throws Error ("dump N: no view 'W'; it has ...") for a wanted view, a name
// or an id, the step does not have: each of the step's items fails with it.
void checkViewsNamed(const OpenStep& step, const std::vector<std::string>& wanted);

// Reads every step's files (no pixels) and lists the items of the span;
// a step that cannot be finished becomes an item carrying the problem.
std::vector<WorkItem> planSpan(const FinishOptions& options);

// Which items share `share` does: longest-processing-time-first over
// `share.count` bins; every job computes the same assignment.
std::vector<std::size_t> itemsOfShare(const std::vector<WorkItem>& items, WorkShare share);

}  // namespace kiln::finish
