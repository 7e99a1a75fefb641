// SPDX-License-Identifier: Apache-2.0
// What shell layers cost (issue 16): the reference volume (256^3 cells, one
// brick) seen from inside in a lon/lat view, rendered as one layer and as
// the paper's 16 shell layers between the same radii (so the same samples),
// one thread, best of alternating runs in this process. Goal: 16 layers
// <= 1.2x one. Also the layers rendered one call each (prepare once, one
// march per layer), the path every layered view took before.
// Run: build/bench/bench_shells [--cells N] [--image WxH] [--layers L] [--repeat R] [--volume star|ml] [--only layers|one]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <fmt/format.h>

#include "kiln/render/renderer.h"
#include "kiln/scenes/reference_scene.h"

namespace {

using namespace kiln;
using Clock = std::chrono::steady_clock;

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

}  // namespace

int main(int argc, char** argv) {
  int cells = 256, width = 1024, height = 512, layers = 16, repeat = 3;
  std::string volume = "star", only;
  double opacityScale = 0.05;  // thin: no ray saturates, so one layer and 16 take the same samples
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--cells") cells = std::atoi(argv[i + 1]);
    else if (flag == "--image") std::sscanf(argv[i + 1], "%dx%d", &width, &height);
    else if (flag == "--layers") layers = std::max(1, std::atoi(argv[i + 1]));
    else if (flag == "--repeat") repeat = std::max(1, std::atoi(argv[i + 1]));
    else if (flag == "--volume") volume = argv[i + 1];
    else if (flag == "--opacity-scale") opacityScale = std::atof(argv[i + 1]);
    else if (flag == "--only") only = argv[i + 1];  // "layers" or "one": just that render (for a profiler)
  }
  scenes::ReferenceScene scene = scenes::loadReferenceScene(scenes::builtinSceneName(), opacityScale);
  scene.cellsPerSide = cells;
  scene.grid.cellSize = {2.0 / cells, 2.0 / cells, 2.0 / cells};
  const scenes::SampledBrick brick = scenes::sampleBrick(scenes::referenceField(volume), scene.grid,
                                                         {{0, 0, 0}, {cells, cells, cells}}, 1, 0, scene.transfer);
  View one = scene.view;
  one.camera.projection = Projection::LonLat;
  one.camera.eye = {0.013, -0.021, 0.017};
  one.camera.lookAt = {1, 0, 0};
  one.width = width, one.height = height;
  one.step = 2.0 / cells / 2;
  one.opacityUnitLength = 2.0 / cells;
  one.earlyTermination = 1;  // every shell sees its own samples
  one.sphereClip.centre = one.camera.eye;
  one.sphereClip.innerRadius = 0.1, one.sphereClip.outerRadius = 0.95;
  View layered = one;
  for (int s = 0; s <= layers; ++s) layered.shellRadii.push_back(0.1 + 0.85 * s / layers);

  const auto renderer = render::createRenderer("raycast");
  render::RenderStats oneStats, layeredStats, perLayerStats;
  double tOne = 1e30, tLayered = 1e30, tPerLayer = 1e30;
  if (only == "layers" || only == "one") {
    for (int r = 0; r < repeat; ++r) (void)renderer->renderLayers(brick.brick, only == "one" ? one : layered, {1, nullptr});
    return 0;
  }
  for (int r = 0; r < repeat; ++r) {
    render::RenderStats s1, s2, s3;
    auto t0 = Clock::now();
    const PartialPlane p = renderer->render(brick.brick, one, 0, {1, &s1});
    tOne = std::min(tOne, since(t0));
    t0 = Clock::now();
    const std::vector<PartialPlane> all = renderer->renderLayers(brick.brick, layered, {1, &s2});
    tLayered = std::min(tLayered, since(t0));
    t0 = Clock::now();
    const auto prepared = renderer->prepare(brick.brick, layered, 1);
    for (std::uint32_t l = 0; l < static_cast<std::uint32_t>(layers); ++l) (void)renderer->render(*prepared, l, {1, &s3});
    tPerLayer = std::min(tPerLayer, since(t0));
    if (p.pixels.empty() || all.size() != static_cast<std::size_t>(layers)) return 1;
    oneStats = s1, layeredStats = s2, perLayerStats = s3;
  }
  fmt::print("shell layers: {} volume, {}^3 cells in one brick, lon/lat {}x{} from inside, radii 0.1..0.95, one thread, "
             "best of {}\n", volume, cells, width, height, repeat);
  fmt::print("  one layer                      {:7.3f} s  {:6.1f} M samples  (baseline)\n", tOne,
             static_cast<double>(oneStats.samplesTaken) * 1e-6);
  fmt::print("  {:2} layers, renderLayers       {:7.3f} s  {:6.1f} M samples  {:.2f}x  (goal <= 1.2x)\n", layers, tLayered,
             static_cast<double>(layeredStats.samplesTaken) * 1e-6, tLayered / tOne);
  fmt::print("  {:2} layers, one call per layer {:7.3f} s  {:6.1f} M samples  {:.2f}x\n", layers, tPerLayer,
             static_cast<double>(perLayerStats.samplesTaken) * 1e-6, tPerLayer / tOne);
  return 0;
}
