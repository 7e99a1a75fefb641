// SPDX-License-Identifier: Apache-2.0
// `kiln demo`: the whole pipeline on the analytic star. The grid is split into
// bricks as solver ranks would own them; each "rank" renders its brick for
// every view and writes its own dump file per dump step (scenes/star_run.h);
// then the finish job composites every step into images.
#pragma once

#include <array>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "kiln/core/view.h"
#include "kiln/formats/dump_file.h"
#include "kiln/finish/finish_span.h"
#include "kiln/scenes/decomposition.h"

namespace kiln::pipelines {

struct DemoOptions {
  std::filesystem::path outputFolder = "kiln-demo";  // dumps/ and images/ go here
  std::array<int, 3> bricks{2, 2, 2};
  int gridCells = 128;  // per side
  int width = 512;
  int height = 512;
  int dumps = 4;
  int threads = 0;  // 0: all
  formats::EncodeOptions encode;  // the dumps' compression (kiln demo --dump-compression)
  std::vector<std::string> extensions{"png", "ppm"};
  bool overwrite = true;
  bool movie = true;  // the CLI also encodes OUT/star.webm (FFmpeg builds)
  bool gallery = false;  // every view kind (scenes::starViewGallery) instead of the two views
};

struct DemoSummary {
  int bricks = 0;
  int dumpFiles = 0;
  double renderSeconds = 0;
  finish::FinishSummary finish;
  std::filesystem::path imageFolder;
};

DemoSummary runDemo(const DemoOptions& options, const std::function<void(const std::string&)>& progress);

}  // namespace kiln::pipelines
