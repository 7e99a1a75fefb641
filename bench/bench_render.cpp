// SPDX-License-Identifier: Apache-2.0
// Render speed on the reference scene of ../shared/bench/scene.json, counted
// as the peer renderers count it: nominal samples = sum over rays of the
// [-1,1]^3 path length / step (../shared/bench/peers/common.py). One brick,
// the scene's opacity and 1/20 of it (so early termination cannot carry the
// result), 1 and all threads. Prints one JSON line per run and a table;
// bench/compare_peers.sh runs the plain C reference caster beside it and
// prints the ratios. Also: the samples taken (empty space and terminated
// rays excluded) and the best time of prepare() alone (classification
// tables and empty-space blocks), which the render's time includes.
// Run: build/bench/bench_render [--scene PATH] [--volume star|ml] [--repeat R] [--write-raw FILE]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <omp.h>

#include "kiln/scenes/reference_scene.h"
#include "kiln/render/renderer.h"

namespace {

using namespace kiln;

}  // namespace

int main(int argc, char** argv) {
  std::string scenePath = "../shared/bench/scene.json", volume = "star", raw;
  int repeat = 3;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--scene") scenePath = argv[i + 1];
    else if (flag == "--volume") volume = argv[i + 1];
    else if (flag == "--repeat") repeat = std::max(1, std::atoi(argv[i + 1]));
    else if (flag == "--write-raw") raw = argv[i + 1];
  }
  if (!std::filesystem::exists(scenePath)) {
    std::fprintf(stderr, "bench_render: %s not found; run from the repository root or pass --scene PATH\n", scenePath.c_str());
    return 2;
  }
  for (double opacity : {1.0, 0.05}) {
    const scenes::ReferenceScene scene = scenes::loadReferenceScene(scenePath, opacity);
    const int n = scene.cellsPerSide;
    const scenes::SampledBrick brick = scenes::sampleBrick(scenes::referenceField(volume), scene.grid,
                                                       {{0, 0, 0}, {n, n, n}}, 1, 0, scene.transfer);
    if (!raw.empty() && opacity == 1.0) {
      // The volume as gen_volumes.py writes it: float32, x fastest, no ghosts.
      std::ofstream out(raw, std::ios::binary);
      const auto g = static_cast<std::size_t>(n + 2);
      for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
          out.write(reinterpret_cast<const char*>(brick.cells.data() + 1 + g * (static_cast<std::size_t>(j) + 1 + g * (k + 1))),
                    static_cast<std::streamsize>(n * sizeof(float)));
    }
    const double nominal = scenes::nominalSamples(scene.view, {{-1, -1, -1}, {1, 1, 1}});
    const auto renderer = render::createRenderer("raycast");
    // The same volume as 1-byte cells scaled to a 256-entry table (Srend's cells).
    std::vector<std::uint8_t> bytes(brick.cells.size());
    for (std::size_t i = 0; i < bytes.size(); ++i)
      bytes[i] = static_cast<std::uint8_t>(std::clamp(brick.cells[i], 0.0f, 1.0f) * 255.0f + 0.5f);
    const render::ColorTable table = render::bakeColorTable(scene.transfer);
    render::Brick byteBrick = brick.brick;
    byteBrick.cells = render::ScaledByteCells{bytes.data(), &table};
    for (const char* cells : {"float32", "uint8"}) {
      const render::Brick& b = std::string(cells) == "uint8" ? byteBrick : brick.brick;
      for (int threads : {1, omp_get_max_threads()}) {
        double best = 1e30, prepareBest = 1e30;
        render::RenderStats stats;
        for (int r = 0; r < repeat; ++r) {
          stats.samplesTaken = 0;
          const auto t0 = std::chrono::steady_clock::now();
          const PartialPlane p = renderer->render(b, scene.view, 0, {threads, &stats});
          best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
          if (p.pixels.empty()) return 1;
          // What the render's own time includes before any ray: tables and empty-space blocks.
          const auto t1 = std::chrono::steady_clock::now();
          (void)renderer->prepare(b, scene.view, threads);
          prepareBest = std::min(prepareBest, std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count());
        }
        std::printf("{\"tool\": \"kiln\", \"field\": \"%s\", \"cells\": \"%s\", \"alpha_scale\": %g, \"threads\": %d, "
                    "\"best_s\": %.4f, \"prepare_s\": %.4f, \"samples\": %.0f, \"taken\": %llu, "
                    "\"msamples_per_s_per_core\": %.1f}\n",
                    volume.c_str(), cells, opacity, threads, best, prepareBest, nominal,
                    static_cast<unsigned long long>(stats.samplesTaken), nominal / best / threads * 1e-6);
      }
    }
  }
  return 0;
}
