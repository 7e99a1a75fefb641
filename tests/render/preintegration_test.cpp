// SPDX-License-Identifier: Apache-2.0
// Pre-integration: on data linear along the rays and a piecewise-linear
// transfer function with a narrow opaque band, every step's colour is the
// exact emission-absorption integral, whatever the step (checked against the
// integral computed here independently, by fine quadrature in double);
// point sampling at the same steps is not. Float and 1-byte cells, the
// packets and the scalar loop, empty space skipped only where a step adds
// nothing, and RGB cells refused by name.
#include "kiln_test.h"

#include <cmath>
#include <cstring>
#include <limits>

#include <fmt/format.h>

#include "kiln/core/error.h"
#include "kiln/render/raycast.h"
#include "kiln/render/renderer.h"
#include "plugins/raycast/preintegration.h"

namespace kiln::render {
namespace {

using ::testing::HasSubstr;

constexpr int kCells = 32;
constexpr double kCell = 2.0 / kCells;

// A narrow opaque band at value 0.5 (16/510 wide at its foot), coloured
// differently on its two flanks, over faint material that stops short of
// the volume's faces (so where the lattice starts and ends inside a step
// does not matter); knots at multiples of 1/510, the segment table's positions.
TransferFunction bandTransfer() {
  return TransferFunction({{0, 0.1f, 0.2f, 0.9f}, {0.5f, 1.0f, 0.6f, 0.1f}, {1, 0.9f, 0.9f, 0.9f}},
                          {{0, 0.0f}, {51.0f / 510, 0.0f}, {200.0f / 510, 0.04f}, {247.0f / 510, 0.04f},
                           {255.0f / 510, 0.9f}, {263.0f / 510, 0.04f}, {459.0f / 510, 0.04f}, {460.0f / 510, 0.0f},
                           {1, 0.0f}});
}

// Values (x + 1) / 2 on [-1, 1]^3 (cell-centred, one ghost layer): linear in
// x, so trilinear reconstruction is exact and so is the linear change a
// pre-integrated step assumes.
struct LinearBrick {
  static constexpr int a = kCells + 2;
  std::vector<float> cells = std::vector<float>(static_cast<std::size_t>(a) * a * a);
  std::vector<std::uint8_t> bytes;
  TransferFunction transfer = bandTransfer();
  ColorTable table;
  LinearBrick() {
    for (int k = 0; k < a; ++k)
      for (int j = 0; j < a; ++j)
        for (int i = 0; i < a; ++i) {
          const double x = -1 + (i - 1 + 0.5) * kCell;
          cells[static_cast<std::size_t>(i + a * (j + a * k))] = static_cast<float>((x + 1) / 2);
        }
    table = bakeColorTable(transfer);
  }
  Brick brick() const {
    Brick b;
    b.size = {kCells, kCells, kCells};
    b.ghostWidth = 1;
    b.grid = {{-1, -1, -1}, {kCell, kCell, kCell}};
    b.cells = Float32Cells{cells.data(), 0.0f, 1.0f, &transfer};
    return b;
  }
};

// Looking down +x from x = -3: a ray's sample k sits at x = k step - 3, where
// the value is (k step - 2) / 2; with step a multiple of 1/255 the value of
// every sample is a multiple of 1/510, a position of the segment table.
View alongX(double step) {
  View v;
  v.camera.projection = Projection::Orthographic;
  v.camera.eye = {-3, 0, 0};
  v.camera.lookAt = {0, 0, 0};
  v.camera.up = {0, 0, 1};
  v.camera.orthoHeight = 1.0;
  v.width = v.height = 8;
  v.step = step;
  v.opacityUnitLength = kCell;
  v.earlyTermination = 1;
  v.integration = Integration::PreIntegrated;
  return v;
}

// The emission-absorption integral through the owned box along x, in
// double, a million midpoint steps: colour c(v) sigma(v) T, sigma = -log(1 -
// alpha(v)) / unit. The lattice starts at the first sample inside, so the
// integral starts there too.
PremultipliedRgba exactIntegral(const TransferFunction& transfer, double step) {
  const double start = std::ceil((-1 + 3) / step - 1e-9) * step - 3, end = 1;
  const int n = 1'000'000;
  const double h = (end - start) / n;
  double r = 0, g = 0, b = 0, transmit = 1;
  for (int i = 0; i < n; ++i) {
    const double x = start + (i + 0.5) * h;
    const StraightRgba c = transfer.evaluate(static_cast<float>((x + 1) / 2));
    const double alpha = -std::expm1(h / kCell * std::log1p(-static_cast<double>(c.a)));
    r += transmit * alpha * c.r, g += transmit * alpha * c.g, b += transmit * alpha * c.b;
    transmit *= 1 - alpha;
  }
  return {static_cast<float>(r), static_cast<float>(g), static_cast<float>(b), static_cast<float>(1 - transmit)};
}

float worstChannel(const PremultipliedRgba& p, const PremultipliedRgba& q) {
  return std::max({std::abs(p.r - q.r), std::abs(p.g - q.g), std::abs(p.b - q.b), std::abs(p.a - q.a)});
}

TEST(PreIntegration, EveryStepIsTheExactIntegralOnLinearData) {
  const LinearBrick data;
  const auto packets = createRaycastRenderer(), scalar = createRaycastRenderer({.packets = false});
  for (int levels : {4, 16, 64}) {  // 1/4 cell to 4 cells
    const double step = levels / 255.0;
    const PremultipliedRgba exact = exactIntegral(data.transfer, step);
    ASSERT_GT(exact.a, 0.6f) << "the band must be crossed";
    for (const auto* renderer : {packets.get(), scalar.get()}) {
      RenderStats stats;
      const PartialPlane pre = renderer->render(data.brick(), alongX(step), 0, {1, &stats});
      View pointView = alongX(step);
      pointView.integration = Integration::PointSampled;
      const PartialPlane point = renderer->render(data.brick(), pointView, 0, {1, nullptr});
      const std::string what = fmt::format("step {}/255, {}", levels, stats.kernel);
      // Exact but for the table's quadrature (four midpoints per bin the step crosses).
      for (const PremultipliedRgba& p : pre.pixels) EXPECT_LT(worstChannel(p, exact), 5e-4f) << what;
      // Point sampling at 4 cells lands on the band's peak and takes it for the whole step.
      if (levels == 64) {
        EXPECT_GT(worstChannel(point.pixels.front(), exact), 0.05f) << what;
      }
    }
  }
}

TEST(PreIntegration, OneByteCellsIntegrateTheirColourTable) {
  LinearBrick data;
  // The linear values rounded to bytes (piecewise linear, not linear):
  // against the converged point-sampled render of the same cells.
  for (float v : data.cells) data.bytes.push_back(static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255)));
  Brick brick = data.brick();
  brick.cells = ScaledByteCells{data.bytes.data(), &data.table};
  const View view = alongX(16 / 255.0);
  const PartialPlane packets = createRaycastRenderer()->render(brick, view);
  const PartialPlane scalar = createRaycastRenderer({.packets = false})->render(brick, view);
  View pointView = view;
  pointView.integration = Integration::PointSampled;
  pointView.step = view.step / 64;  // the point-sampled limit
  const PartialPlane converged = createRaycastRenderer({.packets = false})->render(brick, pointView);
  for (std::size_t i = 0; i < scalar.pixels.size(); ++i) {
    EXPECT_LT(worstChannel(packets.pixels[i], scalar.pixels[i]), 1e-4f);
    EXPECT_LT(worstChannel(scalar.pixels[i], converged.pixels[i]), 2e-2f) << "pixel " << i;
  }
  EXPECT_GT(scalar.pixels.front().a, 0.5f);
}

// Empty space between two transparent runs of the transfer function: values
// 0.2 below x = 0 and 0.8 above it, an opaque band at 0.5 between. A step
// longer than a block can go from an empty block of the lower run over the
// one block that holds the jump to an empty block of the upper run: the
// band lies inside that step and must be integrated. Steps with both ends in
// empty blocks of one run are skipped unread.
TEST(PreIntegration, EmptySpaceIsSkippedWithinATransparentRunNotAcrossTheBand) {
  LinearBrick data;
  for (int k = 0; k < LinearBrick::a; ++k)
    for (int j = 0; j < LinearBrick::a; ++j)
      for (int i = 0; i < LinearBrick::a; ++i)
        data.cells[static_cast<std::size_t>(i + LinearBrick::a * (j + LinearBrick::a * k))] = i - 1 < kCells / 2 ? 0.2f : 0.8f;
  data.transfer = TransferFunction({{0, 1.0f, 0.5f, 0.2f}, {1, 1.0f, 0.5f, 0.2f}},
                                   {{0, 0.0f}, {0.47f, 0.0f}, {0.5f, 0.8f}, {0.53f, 0.0f}, {1, 0.0f}});
  data.table = bakeColorTable(data.transfer);
  for (float v : data.cells) data.bytes.push_back(static_cast<std::uint8_t>(std::lround(v * 255)));
  const auto packets = createRaycastRenderer(), scalar = createRaycastRenderer({.packets = false});
  const double step = 6 * kCell;  // 1.5 blocks
  for (const bool bytes : {false, true}) {
    for (int shift = 0; shift < 12; ++shift) {  // the lattice at 12 offsets through one step
      View view = alongX(step);
      view.camera.eye.x -= shift * step / 12;
      view.camera.lookAt.x = view.camera.eye.x + 3;
      Brick brick = data.brick();
      if (bytes) brick.cells = ScaledByteCells{data.bytes.data(), &data.table};
      RenderStats fastStats, slowStats;
      const PartialPlane fast = packets->render(brick, view, 0, {1, &fastStats});
      const PartialPlane slow = scalar->render(brick, view, 0, {1, &slowStats});
      const std::string what = fmt::format("{} cells, lattice shifted {}/12 of a step", bytes ? "byte" : "float", shift);
      ASSERT_EQ(fast.pixels.size(), 64u) << what;
      for (std::size_t i = 0; i < fast.pixels.size(); ++i) {
        EXPECT_GT(slow.pixels[i].a, 0.1f) << what << ": the band inside a step between two runs was skipped";
        EXPECT_LT(worstChannel(fast.pixels[i], slow.pixels[i]), 1e-4f) << what;
      }
      // The step across the jump reads its two ends, and one more where a
      // sample lands in the jump's block; every other step is skipped unread.
      for (const RenderStats* stats : {&fastStats, &slowStats})
        EXPECT_LE(stats->samplesTaken, 3u * 64) << what << ", " << stats->kernel;
    }
  }
}

// The table's clear runs are its transfer function's transparent runs,
// longest first, and every entry with both ends in one is +0 in every
// channel (what lets the packets leave those steps unread).
TEST(PreIntegration, ClearRunsAreTheTransparentRunsAndHoldOnlyZeros) {
  constexpr int n = raycast::PreIntegrationTable::kEntries;
  std::vector<StraightRgba> samples(n, StraightRgba{0.8f, 0.6f, 0.2f, 0.0f});
  for (int i = 101; i <= 200; ++i) samples[static_cast<std::size_t>(i)].a = 0.5f;
  samples[300].a = 0.25f;  // a one-position peak: the runs around it stay apart
  samples[400].a = samples[402].a = 0.25f;  // position 401 alone: no step's four entries fit in it
  // A transparent run with a NaN colour holds NaN entries: not clear.
  for (int i = 450; i <= 460; ++i) samples[static_cast<std::size_t>(i)].a = 0.25f;
  for (int i = 462; i <= 470; ++i) samples[static_cast<std::size_t>(i)].r = std::numeric_limits<float>::quiet_NaN();
  samples[471].a = 0.25f;
  const raycast::PreIntegrationTable table(samples, 2.0);
  const auto& runs = table.clearRuns();
  // Five (the packets take the longest four), longest first, ties in order.
  const std::vector<std::pair<int, int>> expected = {{0, 100}, {201, 299}, {301, 399}, {403, 449}, {472, n - 1}};
  ASSERT_EQ(runs.size(), expected.size());
  for (std::size_t r = 0; r < runs.size(); ++r) {
    EXPECT_EQ(runs[r].from, expected[r].first) << "run " << r;
    EXPECT_EQ(runs[r].to, expected[r].second) << "run " << r;
  }
  const PremultipliedRgba* entries = reinterpret_cast<const PremultipliedRgba*>(table.data());
  static constexpr PremultipliedRgba kZero{};
  for (const auto& run : runs)
    for (int i = run.from; i <= run.to; ++i)
      for (int j = run.from; j <= run.to; ++j)
        ASSERT_EQ(std::memcmp(&entries[static_cast<std::size_t>(i) * n + static_cast<std::size_t>(j)], &kZero, sizeof kZero), 0)
            << i << ", " << j;
  // One position past a run's end the step reaches into opacity.
  EXPECT_GT(entries[100 * n + 101].a, 0.0f);
  EXPECT_GT(entries[299 * n + 300].a, 0.0f);
  EXPECT_TRUE(std::isnan(entries[465 * n + 466].r)) << "the NaN run's entries, which keep it from being clear";
}

// A step inside a transparent run's last bin reads the table (the bilinear
// lookup takes the next position's entries, which are not zero); one a bin
// further in adds exact zeros: the packets' lookup rule against the scalar
// loop's table, on uniform cells (front = back) and on ramps both ways.
TEST(PreIntegration, AStepInARunsLastBinIsLookedUpOneFurtherInIsClear) {
  if (raycastPacketTargets().empty()) GTEST_SKIP() << "no vector target compiled in: no packets to check";
  LinearBrick data;
  data.transfer = TransferFunction({{0, 1.0f, 0.5f, 0.2f}, {1, 1.0f, 0.5f, 0.2f}},
                                   {{0, 0.0f}, {255.0f / 510, 0.0f}, {256.0f / 510, 0.9f}, {1, 0.9f}});
  data.table = bakeColorTable(data.transfer);
  const auto packets = createRaycastRenderer(), scalar = createRaycastRenderer({.packets = false});
  const auto compare = [&](const View& view, const std::string& what, bool opaque) {
    RenderStats stats;
    const PartialPlane fast = packets->render(data.brick(), view, 0, {1, &stats});
    const PartialPlane slow = scalar->render(data.brick(), view, 0, {1, nullptr});
    ASSERT_THAT(stats.kernel, ::testing::StartsWith("packets")) << what;
    for (std::size_t i = 0; i < fast.pixels.size(); ++i) {
      if (opaque) {
        EXPECT_GT(slow.pixels[i].a, 0.05f) << what;
        EXPECT_LT(worstChannel(fast.pixels[i], slow.pixels[i]), 1e-5f) << what << ", " << stats.kernel;
      } else {
        EXPECT_EQ(fast.pixels[i], PremultipliedRgba{}) << what << ", " << stats.kernel;
        EXPECT_EQ(slow.pixels[i], PremultipliedRgba{}) << what;
      }
    }
  };
  // Front = back: uniform cells at table position 255.5 (the run's last
  // bin: looked up, and opaque) and 254.5 (clear: exact zeros).
  for (const double position : {255.5, 254.5}) {
    for (float& v : data.cells) v = static_cast<float>(position / 510);
    compare(alongX(4 / 255.0), fmt::format("uniform cells at table position {}", position), position > 255);
  }
  // Front != back, both ways: a ramp from position 200 to 257 along x, whose
  // steps into and out of the run's last bin must be looked up; looking
  // down -x reverses every step.
  for (int k = 0; k < LinearBrick::a; ++k)
    for (int j = 0; j < LinearBrick::a; ++j)
      for (int i = 0; i < LinearBrick::a; ++i)
        data.cells[static_cast<std::size_t>(i + LinearBrick::a * (j + LinearBrick::a * k))] =
            static_cast<float>((200 + 57.0 * i / (LinearBrick::a - 1)) / 510);
  for (const bool reversed : {false, true}) {
    View view = alongX(4 / 255.0);
    if (reversed) view.camera.eye = {3, 0, 0};
    compare(view, reversed ? "a ramp into the last bin, looking down -x" : "a ramp into the last bin", true);
  }
}

TEST(PreIntegration, RgbCellsAreRefusedByName) {
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(3 * 4 * 4 * 4), 100);
  Brick brick;
  brick.id = 7;
  brick.size = {4, 4, 4};
  brick.cells = Rgb8Cells{rgb.data(), 0.5f};
  View view = alongX(0.1);
  view.name = "sharp";
  try {
    createRaycastRenderer()->render(brick, view);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_THAT(e.what(), HasSubstr("brick 7"));
    EXPECT_THAT(e.what(), HasSubstr("'sharp' is pre-integrated"));
  }
}

TEST(PreIntegration, NeedsOpacityCorrection) {
  View view = alongX(0.1);
  view.opacityCorrection = false;
  KILN_EXPECT_THROW_WITH(validate(view), InvalidArgument,
                         HasSubstr("pre-integration with opacity correction off; expected opacity correction on"));
  view.opacityCorrection = true;
  EXPECT_NO_THROW(validate(view));
}

}  // namespace
}  // namespace kiln::render
