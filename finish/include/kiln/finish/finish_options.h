// SPDX-License-Identifier: Apache-2.0
// What a finish job is asked to do and what it reports: a span of dump
// steps, a list of views, image formats and pieces, a share of the work.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "kiln/core/partial_plane.h"
#include "kiln/core/view.h"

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

// One finished image of a step, handed to FinishOptions::onStep or onImage.
struct FinishedImage {
  const View* view;
  const RgbaImage* image;              // composited over the view's background
  std::optional<std::uint32_t> layer;  // set for layered views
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
  std::uint64_t partialPixels = 0;  // partial pixels read (16 bytes each as the floats composited)
  std::uint64_t storedBytes = 0;  // partial records read from the dumps
  double seconds = 0;
  std::vector<std::string> failures;  // one message per failed item: file, dump, view, what
  bool ok() const { return failures.empty(); }
  void add(const FinishSummary& other);  // sums counts, appends failures (MPI, array tasks)
};

struct FinishOptions {
  std::filesystem::path dumpRoot;
  std::filesystem::path outputFolder;  // empty: write no image files (e.g. only a movie)
  DumpSpan dumps;
  std::vector<std::string> views;      // view names or ids; empty: every view
  std::vector<std::string> extensions{"png"};
  int pngBits = 8;                     // 8 or 16
  int pngCompression = 1;              // zlib level 0..9 (1: fast, the default; 6: zlib's)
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
  int rank = 0;                        // this process's MPI rank, for messages and KILN_FAULT
  // After every item, for progress bars: items done so far of the share's total.
  std::function<void(std::size_t done, std::size_t total, const FinishSummary& sofar)> progress;
  // One line per failure or notable event; may be empty.
  std::function<void(const std::string&)> log;
  // Called once per step, in dump order, with its finished images (an empty
  // list when the step failed): a movie encoder takes frames from here.
  // Needs share.count == 1.
  std::function<void(std::uint64_t dump, const std::vector<FinishedImage>& images)> onStep;
  // Each image as soon as it is finished, then dropped (memory stays one
  // image, however many layers a step has), and the end of each step (ok:
  // none of its items failed): an exploration file is written from these.
  // A throw from onImage fails the item. Needs share.count == 1.
  std::function<void(std::uint64_t dump, const FinishedImage& image)> onImage;
  std::function<void(std::uint64_t dump, bool ok)> onStepEnd;
};

}  // namespace kiln::finish
