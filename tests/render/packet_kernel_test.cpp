// SPDX-License-Identifier: Apache-2.0
// The ray-packet kernel is written once (Highway) and compiled for every
// vector target; each target this CPU has is run explicitly here, and must
// give the scalar loop's pixels: float and 1-byte cells, empty space, NaN
// cells, a shell clip (two runs per ray), the eye inside and outside, depth
// cueing and maximum intensity, point-sampled and pre-integrated, a transfer
// function opaque right above its empty range, an error budget; byte cells
// take exactly the scalar loop's samples. RenderStats::kernel says which one ran.
#include "kiln_test.h"

#include <cmath>
#include <limits>

#include "kiln/core/error.h"
#include "kiln/render/raycast.h"
#include "kiln/render/renderer.h"

namespace kiln::render {
namespace {

using ::testing::HasSubstr;

struct Field {
  static constexpr int n = 40, a = n + 2;
  std::vector<float> cells = std::vector<float>(static_cast<std::size_t>(a) * a * a);
  std::vector<std::uint8_t> bytes;
  TransferFunction transfer{{{0, 0.2f, 0.4f, 1}, {1, 1, 0.8f, 0.1f}}, {{0, 0.0f}, {0.3f, 0.0f}, {1, 0.4f}}};
  // Opaque right above the empty range: the first sample after a jump over
  // empty space weighs as much as any (with the ramp above it weighs ~0).
  TransferFunction steep{{{0, 0.2f, 0.4f, 1}, {1, 1, 0.8f, 0.1f}}, {{0, 0.0f}, {0.3f, 0.0f}, {0.32f, 0.5f}, {1, 0.5f}}};
  ColorTable table, steepTable;
  Field() {
    for (int k = 0; k < a; ++k)
      for (int j = 0; j < a; ++j)
        for (int i = 0; i < a; ++i) {
          const double r = std::hypot(i - 20.5, j - 19.0, k - 21.0) / 20;
          float v = r < 1 ? static_cast<float>(0.5 + 0.5 * std::sin(9 * r) * std::cos(0.3 * i)) : 0.0f;
          if (i == 30 && j == 12) v = std::numeric_limits<float>::quiet_NaN();
          cells[static_cast<std::size_t>(i + a * (j + a * k))] = v;
        }
    for (float v : cells) bytes.push_back(std::isnan(v) ? 0 : static_cast<std::uint8_t>(v * 255));
    table = bakeColorTable(transfer);
    steepTable = bakeColorTable(steep);
  }
  Brick brick(bool asBytes, bool steepTransfer = false) const {
    Brick b;
    b.size = {n, n, n};
    b.ghostWidth = 1;
    b.grid = {{-1, -1, -1}, {2.0 / n, 2.0 / n, 2.0 / n}};
    if (asBytes) b.cells = ScaledByteCells{bytes.data(), steepTransfer ? &steepTable : &table};
    else b.cells = Float32Cells{cells.data(), 0.0f, 1.0f, steepTransfer ? &steep : &transfer};
    return b;
  }
};

View variantView(int variant) {
  View view;
  const bool inside = variant % 2;
  view.camera.eye = inside ? Vec3{0.1, -0.2, 0.05} : Vec3{2.1, -2.7, 1.9};
  view.camera.lookAt = {0.3, 0.4, 0.1};
  view.camera.verticalFovDegrees = inside ? 100 : 35;
  view.width = 37;  // not a multiple of any packet width
  view.height = 29;
  view.step = 0.45 * 2.0 / Field::n;
  view.opacityUnitLength = 2.0 / Field::n;
  if (inside) view.sphereClip = {{0, 0, 0}, 0.3, 0.8};
  if (variant == 2) view.effects.depthCue = 0.6f, view.effects.cueNear = 2, view.effects.cueFar = 6;
  if (variant == 3) view.effects.maximumIntensity = true;
  return view;
}

float maxDifference(const PartialPlane& a, const PartialPlane& b) {
  if (a.rect != b.rect) return std::numeric_limits<float>::infinity();
  RgbaImage x(a.rect.width(), a.rect.height()), y = x;
  x.pixels = a.pixels, y.pixels = b.pixels;
  return kiln::testing::maxDifference(x, y);
}

class PacketTargets : public ::testing::Test {
 protected:
  void TearDown() override { useRaycastPacketTarget(""); }
};

TEST_F(PacketTargets, EveryCompiledTargetThisCpuHasMatchesTheScalarLoop) {
  const std::vector<std::string> targets = raycastPacketTargets();
#if defined(__x86_64__)
  // Every x86-64 machine kiln supports has SSE4; AVX2 and AVX-512 where present.
  ASSERT_FALSE(targets.empty()) << "no vector target compiled in";
  EXPECT_EQ(targets.back(), "SSE4");
#else
  // Elsewhere the kernels are x86's only: nothing to compare (said, not passed).
  if (targets.empty()) GTEST_SKIP() << "no packet target is compiled for this architecture";
#endif
  const Field field;
  const auto packets = createRaycastRenderer(), scalar = createRaycastRenderer({.packets = false});
  for (const std::string& target : targets) {
    ASSERT_TRUE(useRaycastPacketTarget(target)) << target;
    for (bool bytes : {false, true}) {
      std::uint64_t unbudgeted = 0;  // variant 0's samples
      for (int variant = 0; variant < 10; ++variant) {
        // 7, 8: the plain and inside views with the steep transfer function;
        // 9: the plain view with an error budget (steps of 1 to 8 samples).
        const bool steep = variant == 7 || variant == 8;
        const Brick brick = field.brick(bytes, steep);
        View view = variantView(steep ? variant - 7 : variant == 9 ? 0 : variant % 4);
        // 4..6: the plain, inside-with-shell and depth-cued views pre-integrated.
        if (variant >= 4 && variant <= 6) view.integration = Integration::PreIntegrated;
        if (variant == 9) view.maxError = 0.2;  // loose: about half the samples
        RenderStats fastStats, slowStats;
        const PartialPlane fast = packets->render(brick, view, 0, {1, &fastStats});
        const PartialPlane slow = scalar->render(brick, view, 0, {1, &slowStats});
        const std::string what = target + (bytes ? " bytes" : " float") + " variant " + std::to_string(variant);
        EXPECT_THAT(fastStats.kernel, HasSubstr("packets " + target)) << what;
        EXPECT_EQ(slowStats.kernel, "scalar");
        EXPECT_EQ(fastStats.nonFinitePixels, 0u) << what << ": the kernel's own output must be finite";
        float brightest = 0;
        for (const PremultipliedRgba& p : slow.pixels) brightest = std::max(brightest, p.a);
        EXPECT_GT(brightest, 0.3f) << what;
        // FMA rounding can move a sample to the neighbouring table entry:
        // where steep, up to ~2e-3 of corrected opacity for float cells (8185
        // entries) and ~6e-3 for byte cells (2041 entries) per moved sample.
        EXPECT_LT(maxDifference(fast, slow), steep ? (bytes ? 1e-2f : 4e-3f) : 2e-4f) << what;
        // The same samples, not merely a close image: a lane that stepped
        // one sample too many after a jump over empty space changes the
        // picture only where that sample weighs. Byte cells have no NaN (a
        // lane meeting one counts its samples twice, once in the packet and
        // once redone by the scalar loop); a pre-integrated step's front may
        // be read once more or less. (The exact count assumes the packet's
        // FMA positions decide block faces as the scalar loop does: true on
        // every target here; a failure elsewhere may be rounding, not a bug.)
        if (variant == 0) unbudgeted = slowStats.samplesTaken;
        if (variant == 9) {
          EXPECT_LT(slowStats.samplesTaken, unbudgeted * 3 / 4) << what << ": the budget must take long steps";
        }
        if (bytes && view.integration == Integration::PointSampled) {
          EXPECT_EQ(fastStats.samplesTaken, slowStats.samplesTaken) << what;
        } else if (bytes) {
          EXPECT_NEAR(static_cast<double>(fastStats.samplesTaken), static_cast<double>(slowStats.samplesTaken), 2) << what;
        }
      }
    }
  }
}

// A ray of more samples than a lane counts (kMaxLaneSteps, 2^30) goes to the
// scalar loop whole: 2e9 samples along x through 12 cells, the first 1.25e9
// in empty space, then a face opaque at its first sample.
TEST_F(PacketTargets, ARunLongerThanALaneCountsIsMarchedWhole) {
  // A row of 1100 cells along x, at the finest step kiln takes (a millionth
  // of a cell): the face at cell 1080 lies past 2^30 samples.
  constexpr int n = 1100, a = n + 2;
  std::vector<float> cells(static_cast<std::size_t>(a) * 3 * 3);
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < a; ++i) cells[static_cast<std::size_t>(i + a * (j + 3 * k))] = i - 1 >= 1080 ? 1.0f : 0.0f;
  const TransferFunction transfer{{{0, 1, 1, 1}, {1, 1, 1, 1}}, {{0, 0.0f}, {0.02f, 0.9f}, {1, 0.9f}}};
  Brick brick;
  brick.size = {n, 1, 1};
  brick.ghostWidth = 1;
  brick.grid = {{0, 0, 0}, {1.0 / n, 1, 1}};
  brick.cells = Float32Cells{cells.data(), 0.0f, 1.0f, &transfer};
  View view;
  view.camera.projection = Projection::Orthographic;
  view.camera.eye = {-1, 0.5, 0.5};
  view.camera.lookAt = {0, 0.5, 0.5};
  view.camera.up = {0, 0, 1};
  view.camera.orthoHeight = 0.1;
  view.width = view.height = 1;
  view.step = 9e-10;  // 1.11e9 samples through the brick, 1.09e9 before the face
  view.opacityUnitLength = view.step;
  RenderStats stats;
  const PartialPlane image = createRaycastRenderer()->render(brick, view, 0, {1, &stats});
  ASSERT_EQ(image.pixels.size(), 1u);
  EXPECT_THAT(stats.kernel, HasSubstr("packets"));
  EXPECT_GT(image.pixels.front().a, 0.8f) << "the run was cut at 2^30 samples, before the face";
  // A finer step is refused by name, not marched.
  view.step = view.opacityUnitLength = 5e-10;
  KILN_EXPECT_THROW_WITH(createRaycastRenderer()->render(brick, view, 0, {1, nullptr}), kiln::InvalidArgument,
                         HasSubstr("expected at least 1/1048576 of it"));
}

TEST_F(PacketTargets, AnUnknownTargetIsRefusedAndScalarPinsTheScalarLoop) {
  EXPECT_FALSE(useRaycastPacketTarget("AVX9000"));
  ASSERT_TRUE(useRaycastPacketTarget("SCALAR") || useRaycastPacketTarget("EMU128"));
  const Field field;
  RenderStats stats;
  createRaycastRenderer()->render(field.brick(false), variantView(0), 0, {1, &stats});
  EXPECT_EQ(stats.kernel, "scalar");
}

}  // namespace
}  // namespace kiln::render
