// SPDX-License-Identifier: Apache-2.0
// The finish job (Srend's finish_dump): a span of dump steps and a list of
// views become finished images. The work is a list of items, one per dump
// and view (or per band + polar caps, assembled into a sphere); a job may do
// a share of them (MPI ranks, Slurm array tasks), chosen by estimated cost.
// Partials stream one at a time into the target image.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "kiln/core/partial_plane.h"
#include "kiln/core/view.h"
#include "kiln/formats/dump.h"

namespace kiln::finish {

// Dump numbers first..last (inclusive), every `step` from first.
struct DumpSpan {
  std::optional<std::uint64_t> first, last;
  std::uint64_t step = 1;
  bool contains(std::uint64_t dump) const;
};

// "A:B", "A:B:STEP", "A:", ":B", "A" (one dump) or "" (all). Throws
// InvalidArgument naming the text.
DumpSpan parseDumpSpan(std::string_view text);

// Part `index` of `count` equal-cost shares of the work.
struct WorkShare {
  unsigned index = 0;
  unsigned count = 1;
};

// All partials of one dump step, grouped by view (in memory; tests and
// small tools).
struct AssembledStep {
  std::uint64_t dumpNumber = 0;
  std::map<std::uint32_t, View> views;
  std::map<std::uint32_t, std::vector<PartialPlane>> partials;  // by view id
};

struct DumpFile {
  std::filesystem::path path;
  formats::DumpContents contents;
};

// Checks that the files form one complete step (same dump number, every
// writer 0..count-1 exactly once, identical view records, unique bricks per
// view and layer) and groups the partials. Throws Error naming the files.
AssembledStep assembleStep(std::uint64_t dumpNumber, std::vector<DumpFile> files);

// The finished image of one view from partials in memory: visibility order,
// "over", background.
RgbaImage finishView(const View& view, const std::vector<PartialPlane>& partials, long long* nonFinite = nullptr);

// One finished view of a step, handed to FinishOptions::onStep.
struct FinishedImage {
  const View* view;
  const RgbaImage* image;              // composited over the view's background
  std::optional<std::uint32_t> layer;  // set for layered views
};

struct FinishOptions {
  std::filesystem::path dumpRoot;
  std::filesystem::path outputFolder;  // empty: write no image files (e.g. only a movie)
  DumpSpan dumps;
  std::vector<std::string> views;      // view names or ids; empty: every view
  std::vector<std::string> extensions{"png"};
  int pngBits = 8;                     // 8 or 16
  int tilesRight = 1, tilesDown = 1;   // also write each image cut into this grid
  double windowDegrees = 0;            // > 0: also write lon/lat windows of this size
  bool assembleSpheres = true;         // band + north + south -> "<prefix>sphere" images
  bool layersKeepAlpha = true;         // shell layers: no background, straight-alpha PNG / premultiplied EXR
  int fanIn = 0;                       // compositing tree (0: flat), see CompositeOptions
  // > 0: finish single views this many rows at a time and stream the rows to
  // the image files, for targets too large to hold (16384 x 8192 float is
  // 2 GiB). Sphere groups, tiles and windows need whole images.
  int bandRows = 0;
  bool overwrite = false;              // false: keep images newer than their dumps
  bool writeLatest = false;            // also replace "{dump}=latest" images (follow mode)
  WorkShare share;
  // After every item, for progress bars: items done so far of the share's total.
  std::function<void(std::size_t done, std::size_t total, const struct FinishSummary& sofar)> progress;
  // One line per failure or notable event; may be empty.
  std::function<void(const std::string&)> log;
  // Called once per step, in dump order, with its finished images (an empty
  // list when the step failed): a movie encoder takes frames from here.
  // Needs share.count == 1.
  std::function<void(std::uint64_t dump, const std::vector<FinishedImage>& images)> onStep;
};

struct FinishSummary {
  int items = 0;          // (dump, view) items of this share
  int itemsFinished = 0;  // composited this time
  int itemsSkipped = 0;   // every image already complete and newer than the dumps
  int itemsFailed = 0;
  int stepsFinished = 0;  // steps none of whose items failed
  int imagesWritten = 0;
  int imagesKept = 0;     // already present and up to date, not rewritten
  long long nonFinitePixels = 0;
  std::uint64_t partials = 0;
  std::uint64_t pixelBytes = 0;   // partial pixels read, at their stored precision
  std::uint64_t storedBytes = 0;  // partial records read from the dumps
  double seconds = 0;
  std::vector<std::string> failures;  // one message per failed item: file, dump, view, what
  bool ok() const { return failures.empty(); }
  void add(const FinishSummary& other);  // sums counts, appends failures (MPI, array tasks)
};

// Never throws for bad dumps: a failed item is reported in `failures`, every
// image it wrote is complete (writes are atomic), and the other items go on.
// Throws InvalidArgument for bad options and IoError when the dump root
// cannot be listed.
FinishSummary finishSpan(const FinishOptions& options);

// One unit of finish work, as planned (for `kiln jobs plan` and tests).
struct WorkItem {
  std::uint64_t dump = 0;
  std::vector<View> views;                  // one view, or band + north + south
  std::vector<std::uint32_t> layers;        // layers present in the partials
  std::vector<std::filesystem::path> files; // the step's dump files
  std::uint64_t storedBytes = 0;            // of these views' partial records
  double cost = 0;                          // estimated seconds
  std::string problem;                      // set: the item fails with this message
};

std::vector<WorkItem> planSpan(const FinishOptions& options);

// Which items share `share` does: longest-processing-time-first over
// `share.count` bins; every job computes the same assignment.
std::vector<std::size_t> itemsOfShare(const std::vector<WorkItem>& items, WorkShare share);

// The end-of-run marker a solver writes (formats::writeEndMarker) makes
// `kiln finish --follow` stop; see follow.h.

}  // namespace kiln::finish
