// SPDX-License-Identifier: Apache-2.0
// Hard cases that must stay numerically stable (label "hard"; `ctest -L hard`
// runs them alone). Each asserts a property against an analytic or
// high-precision answer, partition invariance, or finiteness.
#include "kiln_test.h"

#include <cmath>
#include <cstring>
#include <limits>

#include "kiln/core/camera_rays.h"
#include "kiln/finish/composite.h"
#include "kiln/finish/finish_span.h"
#include "kiln/scenes/analytic_fields.h"
#include "kiln/render/renderer.h"

namespace kiln::render {
namespace {

using kiln::testing::maxDifference;

// A uniform slab of `cells` cells along z, x and y one cell: every ray of a
// top-down orthographic view crosses `thickness` of constant material.
struct Slab {
  std::vector<float> values;
  TransferFunction transfer;
  Brick brick;
  Slab(int cells, float alpha, float value = 0.5f)
      : values(static_cast<std::size_t>(3 * 3 * (cells + 2)), value),
        transfer({{0, 1, 1, 1}, {1, 1, 1, 1}}, {{0, alpha}, {1, alpha}}) {
    brick.size = {1, 1, cells};
    brick.ghostWidth = 1;
    brick.grid.cellSize = {1, 1, 1.0 / cells};
    brick.cells = Float32Cells{values.data(), 0, 1, &transfer};
  }
};

View topDown(double step, double unit) {
  View v;
  v.camera.projection = Projection::Orthographic;
  v.camera.eye = {0.5, 0.5, 3};
  v.camera.lookAt = {0.5, 0.5, 0};
  v.camera.up = {0, 1, 0};
  v.camera.orthoHeight = 0.5;
  v.width = v.height = 3;
  v.step = step;
  v.opacityUnitLength = unit;
  v.earlyTermination = 1;
  return v;
}

// The lattice takes floor-ish(thickness / step) samples; the exact opacity of
// n samples of corrected alpha: 1 - (1 - a)^(n step / unit).
double latticeOpacity(const View& v, double alpha, std::int64_t samples) {
  return -std::expm1(static_cast<double>(samples) * v.step / v.opacityUnitLength * std::log1p(-alpha));
}

TEST(HardCases, OpacityNearOneWithTinyStepsMatchesTheAnalyticTransmittance) {
  const Slab slab(64, 0.999999f);
  const View v = topDown(1.0 / 65536, 1.0);  // 65536 samples through the unit slab
  RenderStats stats;
  const PartialPlane p = createRenderer("raycast")->render(slab.brick, v, 0, {1, &stats});
  // The transmittance left is about 1e-6: it must survive to float's
  // spacing below 1 (6e-8), so alpha 1 (nothing left) fails.
  const double expected = latticeOpacity(v, slab.transfer.evaluate(0.5f).a, 65536);
  ASSERT_GT(1.0 - expected, 5e-7);
  EXPECT_NEAR(1.0 - p.at(1, 1).a, 1.0 - expected, 1e-7);
  // White, premultiplied: the colour sums 65,536 terms (compensated), 4 ulps.
  EXPECT_NEAR(1.0 - p.at(1, 1).r, 1.0 - expected, 5e-7);
}

TEST(HardCases, OpacityNearZeroWithHugeStepsKeepsItsPrecision) {
  // Each sample spans 1000 opacity units of alpha 1e-7: 1 - (1 - 1e-7)^1000,
  // 1e-4, kept to float precision (nothing rounds to 0); and 10^4 units of
  // alpha 0.3 in one step saturate at exactly 1, never above.
  const Slab slab(4, 1e-7f);
  const View v = topDown(0.75, 0.00075);  // rays from z = 3 cross z in [0, 1): samples t = 2.25 and 3.0
  const PartialPlane p = createRenderer("raycast")->render(slab.brick, v, 0, {1});
  const double a = slab.transfer.evaluate(0.5f).a;
  EXPECT_NEAR(p.at(1, 1).a, latticeOpacity(v, a, 2), 2e-10);
  EXPECT_GT(p.at(1, 1).a, 0.0f);
  const Slab dense(4, 0.3f);
  const View huge = topDown(0.75, 0.75 / 1e4);  // 10^4 units in one step: opaque, not above 1
  const PartialPlane q = createRenderer("raycast")->render(dense.brick, huge, 0, {1});
  EXPECT_FLOAT_EQ(q.at(1, 1).a, 1.0f);
  EXPECT_LE(q.at(1, 1).r, q.at(1, 1).a);
}

TEST(HardCases, ThousandsOfStackedPartialsCompositeToTheAnalyticOpacity) {
  View v;
  v.width = v.height = 4;
  std::vector<PartialPlane> partials(4096);
  for (std::size_t i = 0; i < partials.size(); ++i) {
    partials[i].brickId = static_cast<std::uint32_t>(i);
    partials[i].brickBox = {{-0.5, -0.5, -10.0 + 0.004 * i}, {0.5, 0.5, -10.0 + 0.004 * (i + 1)}};
    partials[i].rect = {0, 0, 4, 4};
    partials[i].pixels.assign(16, {0.0005f, 0.0002f, 0.0001f, 0.001f});
  }
  v.camera.eye = {0, 0, -20};
  v.camera.lookAt = {0, 0, 0};
  for (int fanIn : {0, 2, 16}) {
    finish::CompositeOptions o;
    o.fanIn = fanIn;
    const RgbaImage image = finish::compositeView(v, finish::MemoryFeed(partials), o);
    const double alpha = 1 - std::pow(0.999, 4096.0);
    EXPECT_NEAR(image.at(2, 2).a, alpha, 2e-5) << "fan-in " << fanIn;
    EXPECT_NEAR(image.at(2, 2).r, 0.5 * alpha, 1e-5) << "fan-in " << fanIn;
    for (const PremultipliedRgba& p : image.pixels) ASSERT_TRUE(isFinite(p));
  }
}

// The star sampled into the bricks of `cuts`, rendered and finished.
// `stats` (optional) gathers what the renderer did, the kernels' own
// non-finite pixels included (Renderer::render counts them before it makes
// them transparent).
RgbaImage renderSplit(const View& view, const scenes::AxisCuts& cuts, int cells, const scenes::ScalarField& field,
                      RenderStats* stats = nullptr) {
  const TransferFunction transfer = scenes::StarField::transferFunction();
  const auto renderer = createRenderer("raycast");
  std::vector<PartialPlane> partials;
  const auto extents = scenes::decompose(cuts);
  for (std::size_t b = 0; b < extents.size(); ++b) {
    const scenes::SampledBrick s =
        scenes::sampleBrick(field, scenes::unitCubeGrid(cells), extents[b], 1, static_cast<std::uint32_t>(b), transfer);
    partials.push_back(renderer->render(s.brick, view, 0, {1, stats}));
  }
  return finish::compositeView(view, finish::MemoryFeed(partials));
}

View starView(Projection p, Vec3 eye, int w, int h) {
  View v;
  v.camera.projection = p;
  v.camera.eye = eye;
  v.camera.lookAt = {0.3, 0.2, 0.1};
  v.camera.verticalFovDegrees = 60;
  v.camera.orthoHeight = 2;
  v.width = w;
  v.height = h;
  v.step = 0.5 * 2.0 / 16;
  v.opacityUnitLength = 2.0 / 16;
  return v;
}

TEST(HardCases, RaysAlongBrickFacesGridLinesAndEyesOnCornersMatchOneBrick) {
  const scenes::StarField star{0.3};
  const scenes::AxisCuts one{{{0, 16}, {0, 16}, {0, 16}}}, split{{{0, 8, 16}, {0, 8, 16}, {0, 8, 16}}};
  // Orthographic along z with an odd width: the middle column of rays runs
  // exactly in the brick face x = 0, the middle row in y = 0, and every ray
  // along a grid line of cell edges x, y = k / 8.
  View along = starView(Projection::Orthographic, {0, 0, 3}, 17, 17);
  along.camera.lookAt = {0, 0, 0};
  along.camera.up = {0, 1, 0};
  along.camera.orthoHeight = 2.0 * 17 / 16;
  EXPECT_LE(maxDifference(renderSplit(along, one, 16, star), renderSplit(along, split, 16, star)), 1.0f / 255);
  // Perspective eyes on the corner of eight bricks, on a face, and inside one.
  for (Vec3 eye : {Vec3{0, 0, 0}, Vec3{0, 0.31, -0.27}, Vec3{0.13, 0.31, -0.27}})
    EXPECT_LE(maxDifference(renderSplit(starView(Projection::Perspective, eye, 24, 24), one, 16, star),
                            renderSplit(starView(Projection::Perspective, eye, 24, 24), split, 16, star)),
              1.0f / 255)
        << toString(eye);
}

TEST(HardCases, OneCellBricksMatchOneBrick) {
  const scenes::StarField star{0.5};
  std::vector<std::int64_t> every;
  for (int i = 0; i <= 6; ++i) every.push_back(i);
  const View v = starView(Projection::Perspective, {1.2, -2.6, 1.4}, 20, 20);
  const scenes::AxisCuts one{{{0, 6}, {0, 6}, {0, 6}}}, cells{{every, every, every}};  // 216 bricks of 1 cell
  EXPECT_LE(maxDifference(renderSplit(v, one, 6, star), renderSplit(v, cells, 6, star)), 1.0f / 255);
}

TEST(HardCases, LonLatViewsAreContinuousAcrossTheDateLineAndSingleAtThePoles) {
  const scenes::StarField star{0.2};
  const scenes::AxisCuts split{{{0, 7, 16}, {0, 9, 16}, {0, 16}}};
  const RgbaImage sphere = renderSplit(starView(Projection::Sphere, {0.05, 0.02, -0.03}, 128, 64), split, 16, star);
  // The date line: columns 0 and W-1 look half a pixel either side of +-180.
  float seam = 0, neighbours = 0;
  for (int y = 4; y < 60; ++y) {
    const auto d = [&](int a, int b) {
      const PremultipliedRgba p = sphere.at(a, y), q = sphere.at(b, y);
      return std::abs(p.r - q.r) + std::abs(p.a - q.a);
    };
    seam = std::max(seam, d(0, 127));
    neighbours = std::max(neighbours, d(1, 0));
  }
  EXPECT_LE(seam, 1.5f * neighbours + 1e-3f) << "no seam at the date line";
  // The poles: the top row's 128 directions all lie within 1.4 degrees of north.
  float spread = 0;
  for (int x = 1; x < 128; ++x) spread = std::max(spread, std::abs(sphere.at(x, 0).a - sphere.at(0, 0).a));
  EXPECT_LT(spread, 0.05f);
  for (const PremultipliedRgba& p : sphere.pixels) ASSERT_TRUE(isFinite(p));
}

TEST(HardCases, NanInfAndDenormalCellsNeverReachTheImage) {
  const auto hostile = [](Vec3 p) {
    const float v = scenes::StarField{0.1}(p);
    const int pick = static_cast<int>(std::floor((p.x + 1) * 8)) * 7 + static_cast<int>(std::floor((p.y + 1) * 8)) * 3;
    switch (pick % 5) {
      case 0: return std::numeric_limits<float>::quiet_NaN();
      case 1: return std::numeric_limits<float>::infinity();
      case 2: return -std::numeric_limits<float>::infinity();
      case 3: return std::numeric_limits<float>::denorm_min() * 3;
      default: return v;
    }
  };
  const View v = starView(Projection::Perspective, {1.2, -2.6, 1.4}, 24, 24);
  RenderStats stats;
  const RgbaImage one = renderSplit(v, {{{0, 16}, {0, 16}, {0, 16}}}, 16, hostile, &stats);
  const RgbaImage split = renderSplit(v, {{{0, 5, 16}, {0, 11, 16}, {0, 8, 16}}}, 16, hostile, &stats);
  // The kernels themselves make no bad pixel: nothing was scrubbed.
  EXPECT_EQ(stats.nonFinitePixels, 0u);
  float brightest = 0;
  for (const PremultipliedRgba& p : one.pixels) {
    ASSERT_TRUE(isFinite(p));
    ASSERT_LE(p.r, p.a + 1e-6f);
    brightest = std::max(brightest, p.a);
  }
  EXPECT_GT(brightest, 0.2f) << "the valid cells must show";
  EXPECT_LE(maxDifference(one, split), 1.0f / 255);
}

TEST(HardCases, ZeroAlphaColorTablesGiveNothingAndSkipEverything) {
  std::vector<std::uint8_t> values(10 * 10 * 10);
  for (std::size_t i = 0; i < values.size(); ++i) values[i] = static_cast<std::uint8_t>(i * 37);
  ColorTable table{};
  for (std::size_t i = 0; i < table.size(); ++i) table[i] = {1, 0.5f, 0.2f, 0};
  Brick b;
  b.size = {8, 8, 8};
  b.ghostWidth = 1;
  b.grid.origin = {-1, -1, -1};
  b.grid.cellSize = {0.25, 0.25, 0.25};
  b.cells = ScaledByteCells{values.data(), &table};
  RenderStats stats;
  const PartialPlane p = createRenderer("raycast")->render(b, starView(Projection::Perspective, {1.2, -2.6, 1.4}, 32, 32), 0, {1, &stats});
  for (const PremultipliedRgba& px : p.pixels) ASSERT_EQ(px, PremultipliedRgba{});
  EXPECT_EQ(stats.samplesTaken, 0u) << "every block is empty: no sample is taken";
}

TEST(HardCases, OneByOneAndSixteenThousandWideImages) {
  const scenes::StarField star{0.4};
  const scenes::AxisCuts one{{{0, 16}, {0, 16}, {0, 16}}};
  // A 1x1 image is the centre ray: the centre pixel of a 9x9 image.
  View tiny = starView(Projection::Perspective, {1.2, -2.6, 1.4}, 1, 1), nine = tiny;
  nine.width = nine.height = 9;
  EXPECT_EQ(renderSplit(tiny, one, 16, star).at(0, 0), renderSplit(nine, one, 16, star).at(4, 4));
  // 16384 x 8192: a small brick far away lands where the projection says,
  // and compositing just its region needs no 2 GiB target.
  View huge = starView(Projection::Perspective, {0, -40, 0}, 16384, 8192);
  huge.camera.lookAt = {0, 0, 0};
  huge.camera.verticalFovDegrees = 10;
  const TransferFunction transfer = scenes::StarField::transferFunction();
  const scenes::SampledBrick s = scenes::sampleBrick(star, scenes::unitCubeGrid(16), {{0, 0, 0}, {16, 16, 16}}, 1, 0, transfer);
  const PartialPlane p = createRenderer("raycast")->render(s.brick, huge);
  const PixelRect expected = CameraRays(huge).screenRect(s.brick.worldBox());
  EXPECT_EQ(p.rect, expected);
  // The unit cube at distance 40 with a 10-degree field: about 1/3.5 of the
  // image height across, centred.
  EXPECT_NEAR(0.5 * (p.rect.x0 + p.rect.x1), 8192, 2);
  EXPECT_NEAR(0.5 * (p.rect.y0 + p.rect.y1), 4096, 2);
  finish::CompositeOptions region;
  region.region = p.rect;
  const RgbaImage crop = finish::compositeView(huge, finish::MemoryFeed({p}), region);
  EXPECT_EQ(crop.width, p.rect.width());
  float alpha = 0;
  for (const PremultipliedRgba& px : crop.pixels) {
    ASSERT_TRUE(isFinite(px));
    alpha = std::max(alpha, px.a);
  }
  EXPECT_GT(alpha, 0.3f);
  EXPECT_EQ(crop.at(crop.width / 2, crop.height / 2), p.at(p.rect.x0 + crop.width / 2, p.rect.y0 + crop.height / 2));
}

TEST(HardCases, ErrorFallsMonotonicallyAsTheStepShrinks) {
  // Against the same render at 1/32 cell, for each filter: halving the step
  // always lowers the error (nearest at first order, trilinear and cubic at
  // about second on the star, which fades to zero at the volume's faces).
  const scenes::StarField star{0.6};
  const TransferFunction transfer = scenes::StarField::transferFunction();
  const scenes::SampledBrick s = scenes::sampleBrick(star, scenes::unitCubeGrid(24), {{0, 0, 0}, {24, 24, 24}}, 2, 0, transfer);
  for (Reconstruction r : {Reconstruction::Nearest, Reconstruction::Trilinear, Reconstruction::CubicBSpline}) {
    View v = starView(Projection::Perspective, {1.2, -2.6, 1.4}, 24, 24);
    v.reconstruction = r;
    v.opacityUnitLength = 2.0 / 24;
    v.earlyTermination = 1;
    v.step = v.opacityUnitLength / 32;
    const PartialPlane reference = createRenderer("raycast")->render(s.brick, v);
    double previous = 1e30;
    for (double cells : {1.0, 0.5, 0.25, 0.125}) {
      v.step = v.opacityUnitLength * cells;
      const PartialPlane p = createRenderer("raycast")->render(s.brick, v);
      double sum = 0;
      for (std::size_t i = 0; i < p.pixels.size(); ++i) sum += std::pow(p.pixels[i].a - reference.pixels[i].a, 2);
      const double rmse = std::sqrt(sum / static_cast<double>(p.pixels.size()));
      EXPECT_LT(rmse, 0.8 * previous) << toString(r) << " at " << cells << " cell";
      previous = rmse;
    }
  }
}

// The sharp case: a narrow opaque band (an isosurface-like peak of the
// transfer function) on a radial field, a sphere of radius 0.5 seen along z.
// Pre-integrated, every ray through the sphere's middle finds the surface at
// every step up to 4 cells (a step whose ends straddle the band integrates
// it); point sampling at 2 and 4 cells steps over it on some rays (holes).
TEST(HardCases, ANarrowBandIsNeverSteppedOverWhenPreIntegrated) {
  constexpr int n = 32;
  const scenes::ScalarField radius = [](Vec3 p) { return static_cast<float>(std::min(length(p), 1.0)); };
  const TransferFunction band({{0, 1, 1, 1}, {1, 1, 1, 1}}, {{0, 0}, {0.48f, 0}, {0.5f, 0.95f}, {0.52f, 0}, {1, 0}});
  const scenes::SampledBrick s = scenes::sampleBrick(radius, scenes::unitCubeGrid(n), {{0, 0, 0}, {n, n, n}}, 1, 0, band);
  View v;
  v.camera.projection = Projection::Orthographic;
  v.camera.eye = {0.013, 0.007, 3};
  v.camera.lookAt = {0.013, 0.007, 0};
  v.camera.up = {0, 1, 0};
  v.camera.orthoHeight = 0.5;  // the middle of the sphere (corners at r 0.35): every ray crosses the band twice
  v.width = v.height = 32;
  v.opacityUnitLength = 2.0 / n;
  v.earlyTermination = 1;
  for (double cells : {0.5, 1.0, 2.0, 4.0}) {
    v.step = cells * 2.0 / n;
    v.integration = Integration::PreIntegrated;
    const PartialPlane pre = createRenderer("raycast")->render(s.brick, v);
    v.integration = Integration::PointSampled;
    const PartialPlane point = createRenderer("raycast")->render(s.brick, v);
    float faintest = 1;
    std::size_t holes = 0;
    for (std::size_t i = 0; i < pre.pixels.size(); ++i) {
      faintest = std::min(faintest, pre.pixels[i].a);
      holes += point.pixels[i].a < 0.5f;
    }
    EXPECT_GT(faintest, 0.5f) << "pre-integrated at " << cells << " cells";
    if (cells >= 2) {
      EXPECT_GT(holes, pre.pixels.size() / 10) << "point sampling at " << cells << " cells";
    }
  }
}

TEST(HardCases, BricksOfMoreThanTwoBillionCellsIndexCorrectly) {
  // 2048 x 1024 x 1102 one-byte cells (2.3e9 with ghosts): a bright cell
  // block placed beyond index 2^31 must show at the pixel it projects to.
  const std::array<int, 3> size{2046, 1022, 1100};
  const std::int64_t nx = size[0] + 2, ny = size[1] + 2, nz = size[2] + 2;
  ASSERT_GT(nx * ny * nz, std::int64_t{1} << 31);
  std::vector<std::uint8_t> values(static_cast<std::size_t>(nx * ny * nz), 0);
  const std::int64_t z0 = 1040;  // (x, y, z) cells 1000.., 500.., 1040..: offsets above 2.18e9
  for (std::int64_t z = z0; z < z0 + 16; ++z)
    for (std::int64_t y = 500; y < 516; ++y) std::memset(&values[static_cast<std::size_t>(1000 + nx * (y + ny * z))], 255, 16);
  ASSERT_GT(1000 + nx * (500 + ny * z0), std::int64_t{1} << 31);
  ColorTable table{};
  for (std::size_t i = 0; i < table.size(); ++i) table[i] = {1, 1, 1, i > 128 ? 1.0f : 0.0f};
  Brick b;
  b.size = size;
  b.ghostWidth = 1;
  b.grid.cellSize = {1, 1, 1};
  b.cells = ScaledByteCells{values.data(), &table};
  // Looking down z from above the block's centre column.
  View v;
  v.camera.projection = Projection::Orthographic;
  v.camera.eye = {1007.5, 507.5, 1300};
  v.camera.lookAt = {1007.5, 507.5, 0};
  v.camera.up = {0, 1, 0};
  v.camera.orthoHeight = 64;
  v.width = v.height = 16;  // 4 world units per pixel: the block covers the middle 4x4 pixels
  v.step = 0.5;
  v.opacityUnitLength = 1;
  const PartialPlane p = createRenderer("raycast")->render(b, v);
  EXPECT_GT(p.at(8, 8).a, 0.99f);
  EXPECT_GT(p.at(7, 7).a, 0.99f);
  EXPECT_EQ(p.at(2, 2).a, 0.0f);
  EXPECT_EQ(p.at(13, 8).a, 0.0f);
}

}  // namespace
}  // namespace kiln::render
