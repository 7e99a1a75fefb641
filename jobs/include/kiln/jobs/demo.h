// SPDX-License-Identifier: Apache-2.0
// `kiln demo`: the whole pipeline on the analytic star. The grid is split into
// bricks as solver ranks would own them; each "rank" renders its brick for
// every view and writes its own dump file per dump step; then the finish job
// composites every step into images.
#pragma once

#include <array>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "kiln/core/view.h"
#include "kiln/finish/finish_span.h"
#include "kiln/jobs/decomposition.h"

namespace kiln::jobs {

struct DemoOptions {
  std::filesystem::path outputFolder = "kiln-demo";  // dumps/ and images/ go here
  std::array<int, 3> bricks{2, 2, 2};
  int gridCells = 128;  // per side
  int width = 512;
  int height = 512;
  int dumps = 4;
  int threads = 0;  // 0: all
  std::vector<std::string> extensions{"png", "ppm"};
  bool overwrite = true;
  bool movie = true;  // the CLI also encodes OUT/star.webm (FFmpeg builds)
  bool gallery = false;  // every view kind (demoViewGallery) instead of the two views
};

struct DemoSummary {
  int bricks = 0;
  int dumpFiles = 0;
  double renderSeconds = 0;
  finish::FinishSummary finish;
  std::filesystem::path imageFolder;
};

// The demo's views for an image size: an oblique perspective view from
// outside, and an orthographic view from above. Step half a cell.
std::vector<View> demoViews(int gridCells, int width, int height);

// Every view kind (for `kiln demo --gallery` and the README): the two above,
// the lon/lat band and both polar caps from the centre, a cut-open
// hemisphere and a stereo pair.
std::vector<View> demoViewGallery(int gridCells, int size);

// Renders every brick of one dump step for every view and writes one dump
// file per brick under dumpRoot. The star's time is dumpNumber * 0.4.
void renderDemoStep(const std::filesystem::path& dumpRoot, std::uint64_t dumpNumber, int gridCells,
                    const AxisCuts& cuts, const std::vector<View>& views, int threads);

DemoSummary runDemo(const DemoOptions& options, const std::function<void(const std::string&)>& progress);

}  // namespace kiln::jobs
