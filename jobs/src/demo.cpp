// SPDX-License-Identifier: Apache-2.0
#include "kiln/jobs/demo.h"

#include <chrono>

#include <fmt/format.h>

#include "kiln/core/error.h"
#include "kiln/formats/dump.h"
#include "kiln/jobs/analytic_fields.h"
#include "kiln/render/renderer.h"

namespace kiln::jobs {
namespace fs = std::filesystem;

std::vector<View> demoViews(int gridCells, int width, int height) {
  const double cell = 2.0 / gridCells;
  View oblique;
  oblique.id = 0;
  oblique.name = "star";
  oblique.camera.projection = Projection::Perspective;
  oblique.camera.eye = {1.6, -3.6, 1.5};
  oblique.camera.lookAt = {0, 0, 0};
  oblique.camera.up = {0, 0, 1};
  oblique.camera.verticalFovDegrees = 34;
  oblique.width = width;
  oblique.height = height;
  oblique.step = 0.5 * cell;
  oblique.opacityUnitLength = cell;
  oblique.background = {0.0f, 0.0f, 0.0f, 1.0f};

  View top = oblique;
  top.id = 1;
  top.name = "star-top";
  top.camera.projection = Projection::Orthographic;
  top.camera.eye = {0, 0, 3};
  top.camera.up = {0, 1, 0};
  top.camera.orthoHeight = 2.3;
  return {oblique, top};
}

std::vector<View> demoViewGallery(int gridCells, int size) {
  std::vector<View> views = demoViews(gridCells, size, size);
  // From the star's centre: the lon/lat band and both polar caps, through the
  // outer shells only (a near sphere hides the core), the paper's inside-out look.
  View band = views[0];
  band.id = 2;
  band.name = "star-lonlat";
  band.camera.projection = Projection::LonLat;
  band.camera.eye = {0, 0, 0};
  band.camera.lookAt = {1, 0, 0};
  band.camera.up = {0, 0, 1};
  band.width = 2 * size;
  band.height = size / 2;
  band.sphereClip = {{0, 0, 0}, 0.35, Box3::kInf};
  View north = band;
  north.id = 3;
  north.name = "star-north";
  north.camera.projection = Projection::NorthPole;
  north.width = north.height = size / 2;
  View south = north;
  south.id = 4;
  south.name = "star-south";
  south.camera.projection = Projection::SouthPole;
  // A hemisphere cut open, and a stereo pair.
  View cut = views[0];
  cut.id = 5;
  cut.name = "star-cut";
  cut.halfSpaces = {{{0, 1, 0}, {0, 0, 0}}};  // the half facing the camera removed
  const auto [left, right] = stereoPair(views[0], 0.25, 4.2, 2.5);
  View l = left, r = right;
  l.id = 6, r.id = 7;
  // Eight concentric shells seen from the centre, each its own layer with
  // alpha: the input of `kiln explore build` (the paper's shell sequences).
  View shells = band;
  shells.id = 8;
  shells.name = "star-shells";
  shells.sphereClip = {};
  for (int i = 0; i <= 8; ++i) shells.shellRadii.push_back(0.1 + 0.85 * i / 8);
  shells.outputPattern = "shells/{view}.layer{layer}.{dump}";
  for (View* v : {&band, &north, &south, &cut, &l, &r, &shells}) views.push_back(*v);
  return views;
}

void renderDemoStep(const fs::path& dumpRoot, std::uint64_t dumpNumber, int gridCells, const AxisCuts& cuts,
                    const std::vector<View>& views, int threads) {
  const StarField field{0.4 * static_cast<double>(dumpNumber)};
  const render::TransferFunction transfer = StarField::transferFunction();
  const render::GridFrame grid = unitCubeGrid(gridCells);
  const std::vector<BrickExtent> extents = decompose(cuts);
  constexpr int kGhost = 1;
  // A rerun with another split must not leave stale rank files in the step.
  std::filesystem::remove_all(formats::dumpStepFolder(dumpRoot, dumpNumber));
  for (std::size_t b = 0; b < extents.size(); ++b) {
    // What one solver rank does in its time loop.
    const SampledBrick sampled = sampleBrick(field, grid, extents[b], kGhost, static_cast<std::uint32_t>(b), transfer);
    const render::Brick& brick = sampled.brick;

    formats::DumpContents dump;
    dump.header = {dumpNumber, static_cast<std::uint32_t>(b), static_cast<std::uint32_t>(extents.size())};
    dump.views = views;
    for (const View& view : views) {
      const auto renderer = render::createRenderer(view.renderer);
      for (PartialPlane& p : render::renderLayers(*renderer, brick, view, threads)) dump.partials.push_back(std::move(p));
    }
    formats::writeDumpFile(formats::dumpFilePath(dumpRoot, dumpNumber, brick.id), dump);
  }
}

DemoSummary runDemo(const DemoOptions& options, const std::function<void(const std::string&)>& progress) {
  if (options.gridCells < 2 || options.gridCells > 2048)
    throw InvalidArgument(fmt::format("--grid {}: expected 2..2048 cells per side", options.gridCells));
  if (options.dumps < 1) throw InvalidArgument(fmt::format("--dumps {}: expected at least 1", options.dumps));
  AxisCuts cuts;
  for (int a = 0; a < 3; ++a) cuts[a] = evenCuts(options.gridCells, options.bricks[a]);
  const std::vector<View> views = options.gallery ? demoViewGallery(options.gridCells, options.width)
                                                  : demoViews(options.gridCells, options.width, options.height);
  for (const View& v : views) validate(v);

  DemoSummary summary;
  summary.bricks = options.bricks[0] * options.bricks[1] * options.bricks[2];
  const fs::path dumpRoot = options.outputFolder / "dumps";
  summary.imageFolder = options.outputFolder / "images";
  for (int d = 0; d < options.dumps; ++d) {
    const auto start = std::chrono::steady_clock::now();
    renderDemoStep(dumpRoot, static_cast<std::uint64_t>(d), options.gridCells, cuts, views, options.threads);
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

}  // namespace kiln::jobs
