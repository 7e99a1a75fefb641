// SPDX-License-Identifier: Apache-2.0
// The finish job: for each dump step of a span, read every dump file, check
// that the step is complete and consistent, composite each view in
// visibility order and write the finished images.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "kiln/core/partial_plane.h"
#include "kiln/core/view.h"
#include "kiln/formats/dump.h"

namespace kiln::finish {

// All partials of one dump step, grouped by view.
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
// view) and groups the partials. Throws Error naming the files at fault.
AssembledStep assembleStep(std::uint64_t dumpNumber, std::vector<DumpFile> files);

// The finished image of one view: visibility order, "over", background.
// Adds the number of non-finite pixels replaced to *nonFinite when given.
RgbaImage finishView(const View& view, const std::vector<PartialPlane>& partials, long long* nonFinite = nullptr);

// <view name>.<dump, 6 digits>.<extension>; for a layered view (shells)
// <view name>.layer<LL>.<dump>.<extension>.
std::string imageFileName(const View& view, std::uint64_t dumpNumber, const std::string& extension,
                          std::optional<std::uint32_t> layer = std::nullopt);

// One finished view of a step, handed to FinishOptions::onStep.
struct FinishedImage {
  const View* view;
  const RgbaImage* image;               // composited over the view's background
  std::optional<std::uint32_t> layer;   // set for layered views
};

struct FinishOptions {
  std::filesystem::path dumpRoot;
  std::filesystem::path outputFolder;  // empty: write no image files (e.g. only a movie)
  std::optional<std::uint64_t> firstDump;  // inclusive; default: the first present
  std::optional<std::uint64_t> lastDump;   // inclusive; default: the last present
  std::vector<std::string> extensions{"png"};
  bool overwrite = false;  // false: an existing image is complete (writes are atomic) and is kept
  std::function<void(const std::string&)> progress;  // one line per step; may be empty
  // Called once per step, in dump order, with its finished images (an empty
  // list when the step failed): a movie encoder takes frames from here.
  std::function<void(std::uint64_t dump, const std::vector<FinishedImage>& images)> onStep;
};

struct FinishSummary {
  int stepsFinished = 0;
  int imagesWritten = 0;
  int imagesKept = 0;  // already present, not rewritten
  long long nonFinitePixels = 0;
  std::vector<std::string> failures;  // one message per failed step
  bool ok() const { return failures.empty(); }
};

// Never throws for a bad step: the step is reported in `failures`, nothing
// of it is written, and the other steps go on. Throws IoError only when the
// dump root itself cannot be listed.
FinishSummary finishSpan(const FinishOptions& options);

}  // namespace kiln::finish
