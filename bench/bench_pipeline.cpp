// SPDX-License-Identifier: Apache-2.0
// What splitting costs: rendering the star as one brick against 2x2x2 and
// 4x4x4 splits (the partials then composited in visibility order), and the
// raw "over" composite. Run: build/bench/bench_pipeline
// Each split's time is printed as a ratio against the one-brick baseline
// measured in the same process.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>

#include "kiln/finish/finish_span.h"
#include "kiln/scenes/analytic_fields.h"
#include "kiln/render/renderer.h"

namespace {

using namespace kiln;

constexpr int kGrid = 96;

struct Prepared {
  std::vector<scenes::SampledBrick> bricks;
};

const render::TransferFunction& transfer() {
  static const render::TransferFunction t = scenes::StarField::transferFunction();
  return t;
}

Prepared prepare(int split) {
  Prepared p;
  const auto grid = scenes::unitCubeGrid(kGrid);
  const auto extents = scenes::decompose({scenes::evenCuts(kGrid, split), scenes::evenCuts(kGrid, split), scenes::evenCuts(kGrid, split)});
  for (std::size_t b = 0; b < extents.size(); ++b)
    p.bricks.push_back(scenes::sampleBrick(scenes::StarField{0.5}, grid, extents[b], 1, static_cast<std::uint32_t>(b), transfer()));
  return p;
}

View benchView() {
  View v;
  v.name = "bench";
  v.camera.eye = {1.6, -3.6, 1.5};
  v.camera.verticalFovDegrees = 34;
  v.width = v.height = 384;
  v.step = 0.5 * 2.0 / kGrid;
  v.opacityUnitLength = 2.0 / kGrid;
  return v;
}

void renderAndFinish(const Prepared& p, const View& view) {
  const auto renderer = render::createRenderer("raycast");
  std::vector<PartialPlane> partials;
  for (const scenes::SampledBrick& b : p.bricks) partials.push_back(renderer->render(b.brick, view));
  RgbaImage image = finish::finishView(view, partials);
  benchmark::DoNotOptimize(image.pixels.data());
}

void BM_RenderAndFinish(benchmark::State& state) {
  const Prepared p = prepare(static_cast<int>(state.range(0)));
  const View view = benchView();
  for (auto _ : state) renderAndFinish(p, view);
  state.counters["bricks"] = static_cast<double>(p.bricks.size());
  state.counters["Mrays/s"] = benchmark::Counter(view.width * view.height * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_RenderAndFinish)->Arg(1)->Arg(2)->Arg(4)->Unit(benchmark::kMillisecond)->UseRealTime();

// Ratios against the one-brick baseline, measured here in the same process.
void printSplitRatios() {
  const View view = benchView();
  const auto best = [&](int split) {
    const Prepared p = prepare(split);
    double bestSeconds = 1e30;
    for (int run = 0; run < 3; ++run) {
      const auto t0 = std::chrono::steady_clock::now();
      renderAndFinish(p, view);
      bestSeconds = std::min(bestSeconds, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    return bestSeconds;
  };
  const double one = best(1);
  std::printf("split cost (best of 3, %dx%d image, %d^3 grid): 1 brick %.3f s", view.width, view.height, kGrid, one);
  for (int split : {2, 4}) std::printf(", %d bricks %.2fx", split * split * split, best(split) / one);
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  printSplitRatios();
  benchmark::Shutdown();
  return 0;
}
