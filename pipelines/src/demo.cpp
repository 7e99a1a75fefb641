// SPDX-License-Identifier: Apache-2.0
#include "kiln/pipelines/demo.h"

#include <chrono>

#include <fmt/format.h>

#include "kiln/core/error.h"
#include "kiln/finish/finish_span.h"
#include "kiln/scenes/star_run.h"

namespace kiln::pipelines {
namespace fs = std::filesystem;
using namespace kiln::scenes;

DemoSummary runDemo(const DemoOptions& options, const std::function<void(const std::string&)>& progress) {
  if (options.gridCells < 2 || options.gridCells > 2048)
    throw InvalidArgument(fmt::format("--grid {}: expected 2..2048 cells per side", options.gridCells));
  if (options.dumps < 1) throw InvalidArgument(fmt::format("--dumps {}: expected at least 1", options.dumps));
  AxisCuts cuts;
  for (int a = 0; a < 3; ++a) cuts[a] = evenCuts(options.gridCells, options.bricks[a]);
  const std::vector<View> views = options.gallery ? starViewGallery(options.gridCells, options.width)
                                                  : starViews(options.gridCells, options.width, options.height);
  for (const View& v : views) validate(v);

  DemoSummary summary;
  summary.bricks = options.bricks[0] * options.bricks[1] * options.bricks[2];
  const fs::path dumpRoot = options.outputFolder / "dumps";
  summary.imageFolder = options.outputFolder / "images";
  for (int d = 0; d < options.dumps; ++d) {
    const auto start = std::chrono::steady_clock::now();
    renderStarStep(dumpRoot, static_cast<std::uint64_t>(d), options.gridCells, cuts, views, options.threads, options.encode);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    summary.renderSeconds += seconds;
    summary.dumpFiles += summary.bricks;
    progress(fmt::format("[{}/{}] render dump {:06}: {} bricks x {} views -> {} dump files in {:.2f} s", d + 1,
                         options.dumps, d, summary.bricks, views.size(), summary.bricks, seconds));
  }

  finish::FinishOptions finish;
  finish.dumpRoot = dumpRoot;
  finish.outputFolder = summary.imageFolder;
  finish.extensions = options.extensions;
  finish.overwrite = options.overwrite;
  finish.dumps = {0, static_cast<std::uint64_t>(options.dumps - 1), 1};
  finish.log = [&](const std::string& line) { progress("finish " + line); };
  finish.progress = [&](std::size_t done, std::size_t total, const finish::FinishSummary& sofar) {
    if (done == total || done % 8 == 0)
      progress(fmt::format("finish [{}/{}] dump x view items: {} images written", done, total, sofar.imagesWritten));
  };
  summary.finish = finish::finishSpan(finish);
  return summary;
}

}  // namespace kiln::pipelines
