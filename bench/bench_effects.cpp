// SPDX-License-Identifier: Apache-2.0
// Effects on demand (issue 7): the plain emission-absorption view through
// the renderer that supports effects, against the same renderer built with
// no optional effect at all ("raycast-plain", this file's second copy of the
// plugin compiled with KILN_RAYCAST_EFFECTS=0), in the same process,
// interleaved, best of N; then what each effect adds over the plain view.
// Run: build/bench/bench_effects [--cells N] [--size S]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "kiln/scenes/analytic_fields.h"
#include "kiln/render/renderer.h"

namespace kiln::render {
void registerRaycastPlain();  // bench/CMakeLists.txt: raycast.cpp built again without effects
}

int main(int argc, char** argv) {
  using namespace kiln;
  int cells = 128, size = 512, repeats = 7;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], "--cells") == 0) cells = std::atoi(argv[i + 1]);
    if (std::strcmp(argv[i], "--size") == 0) size = std::atoi(argv[i + 1]);
  }
  render::registerRaycastPlain();
  const render::TransferFunction transfer = scenes::StarField::transferFunction();
  const scenes::SampledBrick brick =
      scenes::sampleBrick(scenes::StarField{0.7}, scenes::unitCubeGrid(cells), {{0, 0, 0}, {cells, cells, cells}}, 1, 0, transfer);
  View plain;
  plain.width = plain.height = size;
  plain.step = 0.5 * 2.0 / cells;
  plain.opacityUnitLength = 2.0 / cells;
  const auto withEffects = render::createRenderer("raycast");
  const auto noEffects = render::createRenderer("raycast-plain");
  const auto best = [&](const render::Renderer& r, const View& v) {
    double t = 1e30;
    for (int i = 0; i < repeats; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      const PartialPlane p = r.render(brick.brick, v);
      t = std::min(t, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    return t;
  };
  // Interleaved pairs, so drift on this shared machine hits both alike.
  double a = 1e30, b = 1e30;
  for (int round = 0; round < 3; ++round) a = std::min(a, best(*withEffects, plain)), b = std::min(b, best(*noEffects, plain));
  fmt::print("star {}^3, {}x{}, both cores, best of {} x 3\n", cells, size, size, repeats);
  fmt::print("  plain view, renderer with effects:    {:7.1f} ms\n", 1e3 * a);
  fmt::print("  plain view, renderer built without:   {:7.1f} ms   ratio {:.3f} (goal: within 3 %)\n", 1e3 * b, a / b);

  struct Case {
    const char* name;
    void (*apply)(View&);
  };
  const Case cases[] = {
      {"gradient shading, headlight", [](View& v) { v.effects.shading = true; }},
      {"gradient shading, fixed light", [](View& v) { v.effects.shading = true, v.effects.headlight = false, v.effects.lightDirection = {1, -1, 2}; }},
      {"depth cueing", [](View& v) { v.effects.depthCue = 0.6f, v.effects.cueNear = 2.5, v.effects.cueFar = 4.5; }},
      {"maximum-intensity projection", [](View& v) { v.effects.maximumIntensity = true; }},
      {"clip-plane highlight", [](View& v) { v.halfSpaces = {{{0, 1, 0}, {0, 0, 0}}}, v.effects.highlightWidth = 0.03; }},
      {"cubic B-spline reconstruction", [](View& v) { v.reconstruction = Reconstruction::CubicBSpline; }},
      {"nearest reconstruction", [](View& v) { v.reconstruction = Reconstruction::Nearest; }},
  };
  View clipped = plain;
  clipped.halfSpaces = {{{0, 1, 0}, {0, 0, 0}}};
  const double clippedPlain = best(*withEffects, clipped);
  for (const Case& c : cases) {
    View v = plain;
    c.apply(v);
    const double base = v.halfSpaces.empty() ? a : clippedPlain;  // a highlight is compared with the same cut
    const double t = best(*withEffects, v);
    fmt::print("  {:<32} {:7.1f} ms   {:.2f}x the plain view{}\n", c.name, 1e3 * t, t / base,
               v.halfSpaces.empty() ? "" : " (both cut by the same half-space)");
  }
  return 0;
}
