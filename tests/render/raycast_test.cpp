// SPDX-License-Identifier: Apache-2.0
// The raycast renderer against closed-form answers: a constant slab seen
// head-on has opacity 1 - (1 - a)^(L / unit) whatever the step, tiny and
// huge steps included; NaN cells are transparent; threads do not change pixels.
#include "kiln_test.h"

#include <cmath>
#include <limits>
#include <vector>

#include "kiln/core/error.h"
#include "kiln/render/raycast.h"
#include "kiln/render/renderer.h"

namespace kiln::render {
namespace {

using ::testing::HasSubstr;

// A 4x4x4 brick covering [0,1)^3 with one ghost layer, every cell = value.
struct ConstantBrick {
  explicit ConstantBrick(float value) : cells(6 * 6 * 6, value) {
    brick.cells = Float32Cells{cells.data(), 0.0f, 1.0f, nullptr};
    brick.size = {4, 4, 4};
    brick.ghostWidth = 1;
    brick.grid = {{0, 0, 0}, {0.25, 0.25, 0.25}};
  }
  std::vector<float> cells;
  Brick brick;
};

// Orthographic rays along +z, starting at z = -1, through the slab's middle.
View headOnView(double step) {
  View v;
  v.camera.projection = Projection::Orthographic;
  v.camera.eye = {0.5, 0.5, -1};
  v.camera.lookAt = {0.5, 0.5, 0};
  v.camera.up = {0, 1, 0};
  v.camera.orthoHeight = 0.5;
  v.width = v.height = 4;
  v.step = step;
  v.opacityUnitLength = 0.25;
  v.earlyTermination = 1.0;
  return v;
}

PartialPlane renderConstant(float alpha, double step, int threads = 0) {
  ConstantBrick slab(0.5f);
  const TransferFunction transfer({{0, 1.0f, 0.5f, 0.25f}}, {{0, alpha}});
  std::get<Float32Cells>(slab.brick.cells).transfer = &transfer;
  const View view = headOnView(step);
  return createRenderer("raycast")->render(slab.brick, view, 0, {threads});
}

// A transfer function is refused, by point and channel, where its
// positions fall, or a colour or an opacity leaves [0, 1] or is NaN.
TEST(TransferFunction, RefusesPointsOutOfOrderAndChannelsOutsideZeroToOne) {
  using Color = TransferFunction::ColorPoint;
  using Opacity = TransferFunction::OpacityPoint;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<Opacity> ramp{{0, 0}, {1, 1}};
  KILN_EXPECT_THROW_WITH(TransferFunction({{1, 0, 0, 0}, {0, 1, 1, 1}}, ramp), InvalidArgument,
                         HasSubstr("color point 1 has f 0 < 1; expected ascending f"));
  KILN_EXPECT_THROW_WITH(TransferFunction({{0, 0, 0, 0}, {1, 1.5f, 1, 1}}, ramp), InvalidArgument,
                         HasSubstr("color point 1 has r = 1.5; expected 0 <= r, g, b <= 1"));
  KILN_EXPECT_THROW_WITH(TransferFunction({{0, 0, -0.25f, 0}}, ramp), InvalidArgument,
                         HasSubstr("color point 0 has g = -0.25"));
  KILN_EXPECT_THROW_WITH(TransferFunction({{0, 0, 0, nan}}, ramp), InvalidArgument, HasSubstr("color point 0 has b = nan"));
  KILN_EXPECT_THROW_WITH(TransferFunction(std::vector<Color>{{0, 1, 1, 1}}, {{0, 0}, {1, 1.01f}}), InvalidArgument,
                         HasSubstr("opacity point 1 has a = 1.01"));
  EXPECT_NO_THROW(TransferFunction({{0, 0, 0, 0}, {0.5f, 1, 1, 1}, {1, 0, 0.5f, 1}}, ramp));
}

TEST(Raycast, ConstantSlabMatchesClosedForm) {
  const PartialPlane p = renderConstant(0.5f, 0.125);
  ASSERT_EQ(p.rect, (PixelRect{0, 0, 4, 4}));
  const float expected = 1.0f - std::pow(0.5f, 4.0f);  // L = 1, unit = 0.25
  for (const PremultipliedRgba& px : p.pixels) {
    EXPECT_NEAR(px.a, expected, 1e-6);
    EXPECT_NEAR(px.r, expected * 1.0f, 1e-6);
    EXPECT_NEAR(px.g, expected * 0.5f, 1e-6);
    EXPECT_NEAR(px.b, expected * 0.25f, 1e-6);
  }
}

TEST(Raycast, OpacityCorrectionIsExactForTinyAndHugeSteps) {
  const float expected = 1.0f - std::pow(0.5f, 4.0f);
  // One sample of a whole slab, 8, 64 and 1024 samples: the same opacity.
  for (double step : {1.0, 0.125, 1.0 / 64, 1.0 / 1024}) {
    const PartialPlane p = renderConstant(0.5f, step);
    EXPECT_NEAR(p.pixels[5].a, expected, 2e-5) << "step " << step;
  }
}

TEST(Raycast, TinyOpacityKeepsRelativePrecision) {
  // 1 - (1 - 1e-7)^4 ~ 4e-7: a naive float pow(1 - a, e) loses it entirely.
  const double expected = -std::expm1(4.0 * std::log1p(-1e-7));
  const PartialPlane p = renderConstant(1e-7f, 1.0 / 512);
  EXPECT_NEAR(p.pixels[0].a / expected, 1.0, 1e-3);
}

TEST(Raycast, FullyOpaqueTableGivesOpaquePixels) {
  for (double step : {1.0 / 1024, 0.5}) EXPECT_EQ(renderConstant(1.0f, step).pixels[0].a, 1.0f);
}

TEST(Raycast, ARayThatTerminatesIsOpaqueAndKeepsItsColour) {
  // Alpha 0.5 per unit, samples 1/4 unit apart: 1 - 0.5^(k/4) after k
  // samples. Terminating at 0.3, the ray stops at its third sample
  // (0.405), opaque, with the red it gathered (red 1: r = 1 - 0.5^(3/4)).
  ConstantBrick slab(0.5f);
  const TransferFunction transfer({{0, 1.0f, 0.5f, 0.25f}}, {{0, 0.5f}});
  std::get<Float32Cells>(slab.brick.cells).transfer = &transfer;
  View view = headOnView(0.25 * 0.25);
  view.earlyTermination = 0.3;
  const auto check = [&](const PartialPlane& p, const char* kernel) {
    EXPECT_EQ(p.pixels[5].a, 1.0f) << kernel;
    EXPECT_NEAR(p.pixels[5].r, 1.0 - std::pow(0.5, 0.75), 1e-5) << kernel << ": the colour gathered up to the threshold";
  };
  check(createRaycastRenderer()->render(slab.brick, view), "packets");
  check(createRaycastRenderer({.packets = false})->render(slab.brick, view), "scalar");
}

TEST(Raycast, ScaledByteCellsUseTheColorTable) {
  std::vector<std::uint8_t> cells(6 * 6 * 6, 200);
  ColorTable table{};
  table[200] = {0.0f, 1.0f, 0.0f, 0.5f};
  Brick brick;
  brick.cells = ScaledByteCells{cells.data(), &table};
  brick.size = {4, 4, 4};
  brick.ghostWidth = 1;
  brick.grid = {{0, 0, 0}, {0.25, 0.25, 0.25}};
  const PartialPlane p = createRenderer("raycast")->render(brick, headOnView(0.125));
  EXPECT_NEAR(p.pixels[0].a, 0.9375f, 1e-6);
  EXPECT_NEAR(p.pixels[0].g, 0.9375f, 1e-6);
  EXPECT_EQ(p.pixels[0].r, 0.0f);
  // An entry outside [0, 1] (a solver's 0..255 table, say) is refused by index.
  table[17] = {0.0f, 255.0f, 0.0f, 1.0f};
  KILN_EXPECT_THROW_WITH(createRenderer("raycast")->render(brick, headOnView(0.125)), InvalidArgument,
                         HasSubstr("color table entry 17 is (0, 255, 0, 1); expected r, g, b, a in [0, 1]"));
  table[17] = {0.0f, 0.0f, std::numeric_limits<float>::quiet_NaN(), 1.0f};
  KILN_EXPECT_THROW_WITH(validate(brick), InvalidArgument, HasSubstr("color table entry 17"));
}

// A 4x4x4 brick over [0,1)^3 with one ghost layer, for byte cells.
Brick byteBrick(BrickCells kind) {
  Brick brick;
  brick.cells = kind;
  brick.size = {4, 4, 4};
  brick.ghostWidth = 1;
  brick.grid = {{0, 0, 0}, {0.25, 0.25, 0.25}};
  return brick;
}

TEST(Raycast, RgbaCellsCarryTheirOwnOpacity) {
  std::vector<std::uint8_t> cells;
  for (int i = 0; i < 6 * 6 * 6; ++i) cells.insert(cells.end(), {255, 51, 0, 128});
  const Brick brick = byteBrick(Rgba8Cells{cells.data()});
  const PartialPlane p = createRenderer("raycast")->render(brick, headOnView(0.125));
  const float expected = 1.0f - std::pow(1.0f - 128.0f / 255.0f, 4.0f);
  EXPECT_NEAR(p.pixels[0].a, expected, 1e-5);
  EXPECT_NEAR(p.pixels[0].r, expected, 1e-5);
  EXPECT_NEAR(p.pixels[0].g, expected * 0.2f, 1e-5);
  EXPECT_EQ(p.pixels[0].b, 0.0f);
}

TEST(Raycast, RgbCellsUseOneOpacity) {
  std::vector<std::uint8_t> cells;
  for (int i = 0; i < 6 * 6 * 6; ++i) cells.insert(cells.end(), {0, 255, 255});
  const Brick brick = byteBrick(Rgb8Cells{cells.data(), 0.5f});
  const PartialPlane p = createRenderer("raycast")->render(brick, headOnView(0.125));
  EXPECT_NEAR(p.pixels[0].a, 0.9375f, 1e-6);
  EXPECT_NEAR(p.pixels[0].b, 0.9375f, 1e-6);
  EXPECT_EQ(p.pixels[0].r, 0.0f);
  // Opacity 1 makes an opaque solid whatever the step.
  const Brick solid = byteBrick(Rgb8Cells{cells.data(), 1.0f});
  EXPECT_EQ(createRenderer("raycast")->render(solid, headOnView(1.0 / 1024)).pixels[0].a, 1.0f);
}

TEST(Raycast, ImageryAsAOneCellSlab) {
  // A 4x2 RGB map (a legend, terrain) one cell thick, seen from above: each
  // cell's colour lands on its pixels, opaque.
  const std::uint8_t map[4 * 2 * 3] = {255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 0,
                                       0, 255, 255, 255, 0, 255, 128, 128, 128, 255, 255, 255};
  Brick slab;
  slab.cells = Rgb8Cells{map, 1.0f};
  slab.size = {4, 2, 1};
  slab.ghostWidth = 0;
  slab.grid = {{0, 0, 0}, {1, 1, 1}};
  View v;
  v.camera.projection = Projection::Orthographic;
  v.camera.eye = {2, 1, 5};
  v.camera.lookAt = {2, 1, 0};
  v.camera.up = {0, 1, 0};
  v.camera.orthoHeight = 2;
  v.width = 4;
  v.height = 2;  // a pixel per cell: rays through the cell centres
  v.step = 0.25;
  v.opacityUnitLength = 1;
  const PartialPlane p = createRenderer("raycast")->render(slab, v);
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 4; ++i) {
      const std::uint8_t* c = map + 3 * (i + 4 * j);
      const PremultipliedRgba px = p.at(i, 1 - j);  // row 0 at the top: +y is up
      EXPECT_EQ(px.a, 1.0f) << i << "," << j;
      EXPECT_NEAR(px.r, c[0] / 255.0f, 1e-6) << i << "," << j;
      EXPECT_NEAR(px.b, c[2] / 255.0f, 1e-6) << i << "," << j;
    }
}

TEST(Raycast, NanCellsAreTransparent) {
  ConstantBrick slab(std::numeric_limits<float>::quiet_NaN());
  const TransferFunction transfer = TransferFunction::ramp(1.0f);
  std::get<Float32Cells>(slab.brick.cells).transfer = &transfer;
  const PartialPlane p = createRenderer("raycast")->render(slab.brick, headOnView(0.125));
  for (const PremultipliedRgba& px : p.pixels) EXPECT_EQ(px, PremultipliedRgba{});
}

TEST(Raycast, MissingCellsAreTransparentOverExactlyTheirExtent) {
  // Cells with z < 0.5 are missing (NaN), the rest constant: a head-on ray
  // takes exactly the 4 samples in valid cells, none is lost at the border.
  ConstantBrick slab(0.5f);
  for (int k = 0; k < 6; ++k)
    for (int i = 0; i < 36; ++i)
      if (k < 3) slab.cells[static_cast<std::size_t>(k * 36 + i)] = std::numeric_limits<float>::quiet_NaN();
  const TransferFunction transfer({{0, 1.0f, 1.0f, 1.0f}}, {{0, 0.5f}});
  std::get<Float32Cells>(slab.brick.cells).transfer = &transfer;
  const PartialPlane p = createRenderer("raycast")->render(slab.brick, headOnView(0.125));
  for (const PremultipliedRgba& px : p.pixels) EXPECT_NEAR(px.a, 0.75f, 1e-6);  // 1 - 0.5^(0.5 / 0.25)
}

TEST(Raycast, EmptySpaceSkippingIsExact) {
  // 40^3 cells: empty (value 0) except thin bright sheets and a ball, placed
  // next to the 8-cell block boundaries. The same render with a tiny but
  // nonzero alpha for value 0 (so no block is empty and nothing is skipped)
  // must give the same pixels.
  constexpr int n = 40, g = 1, a = n + 2 * g;
  std::vector<float> cells(static_cast<std::size_t>(a) * a * a, 0.0f);
  for (int k = 0; k < a; ++k)
    for (int j = 0; j < a; ++j)
      for (int i = 0; i < a; ++i) {
        const bool sheet = i == 8 || i == 9 || j == 17 || k == 24;
        const double r = std::hypot(i - 30.0, j - 12.0, k - 30.0);
        if (sheet || r < 5) cells[static_cast<std::size_t>(i + a * (j + a * k))] = 0.8f;
      }
  Brick brick;
  brick.size = {n, n, n};
  brick.ghostWidth = g;
  brick.grid = {{-1, -1, -1}, {2.0 / n, 2.0 / n, 2.0 / n}};
  View view;
  view.camera.eye = {2.1, -2.7, 1.9};
  view.width = view.height = 48;
  view.step = 0.37 * 2.0 / n;
  view.opacityUnitLength = 2.0 / n;
  view.earlyTermination = 1.0;
  const TransferFunction skipping({{0, 1, 1, 1}}, {{0, 0.0f}, {0.5f, 0.0f}, {1, 0.3f}});
  const TransferFunction dense({{0, 1, 1, 1}}, {{0, 1e-30f}, {0.5f, 1e-30f}, {1, 0.3f}});
  brick.cells = Float32Cells{cells.data(), 0.0f, 1.0f, &skipping};
  const PartialPlane skipped = createRenderer("raycast")->render(brick, view);
  brick.cells = Float32Cells{cells.data(), 0.0f, 1.0f, &dense};
  const PartialPlane full = createRenderer("raycast")->render(brick, view);
  ASSERT_EQ(skipped.pixels.size(), full.pixels.size());
  float worst = 0, brightest = 0;
  for (std::size_t i = 0; i < full.pixels.size(); ++i) {
    worst = std::max(worst, std::abs(skipped.pixels[i].a - full.pixels[i].a));
    brightest = std::max(brightest, full.pixels[i].a);
  }
  EXPECT_GT(brightest, 0.5f);
  EXPECT_LT(worst, 1e-6f);
}

TEST(Raycast, HalfSpacesAndSpheresClipExactly) {
  // Keep z >= 0.5 of the head-on slab: 4 samples of 8.
  View view = headOnView(0.125);
  view.halfSpaces = {{{0, 0, 1}, {0, 0, 0.5}}};
  ConstantBrick slab(0.5f);
  const TransferFunction transfer({{0, 1.0f, 1.0f, 1.0f}}, {{0, 0.5f}});
  std::get<Float32Cells>(slab.brick.cells).transfer = &transfer;
  PartialPlane p = createRenderer("raycast")->render(slab.brick, view);
  EXPECT_NEAR(p.pixels[5].a, 0.75f, 1e-6);
  // A huge sphere whose surface is (nearly) the plane z = 0.25 near the rays:
  // the 5 samples at z = 0.375 .. 0.875 (z = 0.25 lies just outside).
  view.halfSpaces.clear();
  view.sphereClip = {{0.5, 0.5, 1e6 + 0.25}, 0, 1e6};
  p = createRenderer("raycast")->render(slab.brick, view);
  EXPECT_NEAR(p.pixels[5].a, 1.0f - std::pow(0.5f, 2.5f), 1e-5);
  // Its inside removed instead (a near sphere): the other 3 samples.
  view.sphereClip = {{0.5, 0.5, 1e6 + 0.25}, 1e6, Box3::kInf};
  p = createRenderer("raycast")->render(slab.brick, view);
  EXPECT_NEAR(p.pixels[5].a, 1.0f - std::pow(0.5f, 1.5f), 1e-5);
}

TEST(Raycast, LayersSplitTheSamples) {
  View view = headOnView(0.125);
  view.sphereClip.centre = {0.5, 0.5, -1e6};
  view.shellRadii = {1e6, 1e6 + 0.5, 1e6 + 2};  // layer 0: z in [0, 0.5), layer 1: z >= 0.5
  ConstantBrick slab(0.5f);
  const TransferFunction transfer({{0, 1.0f, 1.0f, 1.0f}}, {{0, 0.5f}});
  std::get<Float32Cells>(slab.brick.cells).transfer = &transfer;
  const auto partials = createRenderer("raycast")->renderLayers(slab.brick, view);
  ASSERT_EQ(partials.size(), 2u);
  EXPECT_EQ(partials[1].layer, 1u);
  EXPECT_NEAR(partials[0].pixels[5].a, 0.75f, 1e-5);
  EXPECT_NEAR(partials[1].pixels[5].a, 0.75f, 1e-5);
  KILN_EXPECT_THROW_WITH(createRenderer("raycast")->render(slab.brick, view, 2), InvalidArgument,
                         HasSubstr("layer 2"), HasSubstr("has 2 layers"));
}

TEST(Raycast, InfiniteCellsClampToTheTableEnds) {
  ConstantBrick slab(std::numeric_limits<float>::infinity());
  const TransferFunction transfer({{0, 0, 0, 1}, {1, 1, 0, 0}}, {{0, 0.0f}, {1, 0.5f}});
  std::get<Float32Cells>(slab.brick.cells).transfer = &transfer;
  const PartialPlane p = createRenderer("raycast")->render(slab.brick, headOnView(0.125));
  EXPECT_NEAR(p.pixels[0].a, 0.9375f, 1e-6);  // the f = 1 entry
  EXPECT_NEAR(p.pixels[0].r, 0.9375f, 1e-6);
}

// Rows split between threads differently must give the same bits: a field
// that varies cell to cell, an image of 37 x 29 (rows and packets that do not
// divide evenly), 1, 2 and 7 threads.
TEST(Raycast, ThreadCountDoesNotChangePixels) {
  ConstantBrick brick(0.0f);
  for (std::size_t i = 0; i < brick.cells.size(); ++i) brick.cells[i] = static_cast<float>((i * 2654435761u) % 997) / 996.0f;
  const TransferFunction transfer({{0, 0, 0, 1}, {1, 1, 0.5f, 0}}, {{0, 0.1f}, {1, 0.9f}});
  std::get<Float32Cells>(brick.brick.cells).transfer = &transfer;
  View view = headOnView(1.0 / 64);
  view.camera.projection = Projection::Perspective;
  view.camera.eye = {0.2, 0.3, -1.5};
  view.camera.verticalFovDegrees = 40;
  view.width = 37, view.height = 29;
  const auto renderer = createRenderer("raycast");
  const PartialPlane one = renderer->render(brick.brick, view, 0, {1});
  ASSERT_GT(one.pixels.size(), 100u);
  float lowest = 1, highest = 0;
  for (const PremultipliedRgba& p : one.pixels)
    if (p.a > 0) lowest = std::min(lowest, p.r), highest = std::max(highest, p.r);
  ASSERT_GT(highest - lowest, 0.05f) << "the pixels differ from one another, so a row given to the wrong ray would show";
  for (int threads : {2, 7}) {
    const PartialPlane many = renderer->render(brick.brick, view, 0, {threads});
    EXPECT_EQ(many.rect, one.rect);
    EXPECT_EQ(many.pixels, one.pixels) << threads << " threads";
  }
}

TEST(Raycast, BrickOffScreenGivesEmptyPartial) {
  ConstantBrick slab(0.5f);
  const TransferFunction transfer = TransferFunction::ramp(0.5f);
  std::get<Float32Cells>(slab.brick.cells).transfer = &transfer;
  View view = headOnView(0.125);
  view.camera.eye = {5.5, 0.5, -1};
  view.camera.lookAt = {5.5, 0.5, 0};
  const PartialPlane p = createRenderer("raycast")->render(slab.brick, view);
  EXPECT_TRUE(p.empty());
  EXPECT_TRUE(p.pixels.empty());
  EXPECT_EQ(p.brickBox, slab.brick.worldBox());
}

// Writes fixed pixels: what the renderer's own check makes of a plugin's output.
class FixedPixelsRenderer final : public Renderer {
 public:
  explicit FixedPixelsRenderer(std::vector<PremultipliedRgba> pixels) : pixels_(std::move(pixels)) {}
  std::string_view name() const override { return "fixed-pixels"; }

 protected:
  std::unique_ptr<PreparedBrick> prepareBrick(const Brick& b, const View& v, int) const override {
    return std::make_unique<PreparedBrick>(b, v);
  }
  void renderInto(const PreparedBrick&, std::uint32_t, const RenderOptions&, PartialPlane& p) const override {
    for (std::size_t i = 0; i < pixels_.size() && i < p.pixels.size(); ++i) p.pixels[i] = pixels_[i];
  }

 private:
  std::vector<PremultipliedRgba> pixels_;
};

// Non-finite and out-of-range pixels become transparent and are counted;
// rounding a few ulps past a bound is clamped; clean pixels are untouched.
TEST(RendererPixelCheck, BadPixelsBecomeTransparentAndRoundingIsClamped) {
  constexpr float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const float ulpsOver = 0.5f + 4e-6f;  // within the check's slack of 1e-5
  struct Case {
    PremultipliedRgba in, out;
    bool bad;
  };
  const std::vector<Case> cases = {
      {{0.1f, 0.2f, 0.3f, 0.5f}, {0.1f, 0.2f, 0.3f, 0.5f}, false},
      {{0, 0, 0, 0}, {0, 0, 0, 0}, false},
      {{0.5f, 0.5f, 0.5f, 1}, {0.5f, 0.5f, 0.5f, 1}, false},
      {{nan, 0, 0, 0.5f}, {}, true},
      {{0, 0, 0, nan}, {}, true},
      {{0, inf, 0, 0.5f}, {}, true},
      {{0, 0, 0, inf}, {}, true},
      {{0, 0, -inf, 0.5f}, {}, true},
      {{0.9f, 0, 0, 0.5f}, {}, true},        // colour above alpha: not premultiplied
      {{0, 0, 0, 1.01f}, {}, true},          // alpha above one
      {{0, 0, 0, -0.01f}, {}, true},         // alpha below zero
      {{0, 0, 0, -4e-6f}, {}, true},         // alpha has no slack below zero
      {{0, -0.01f, 0, 0.5f}, {}, true},      // a negative colour
      {{ulpsOver, 0.1f, 0.1f, 0.5f}, {0.5f, 0.1f, 0.1f, 0.5f}, false},
      {{0.2f, -4e-6f, 0.1f, 0.5f}, {0.2f, 0, 0.1f, 0.5f}, false},
      {{0.2f, 0.2f, 0.2f, 1 + 4e-6f}, {0.2f, 0.2f, 0.2f, 1}, false},
      {{1 + 4e-6f, 0.2f, 0.2f, 1 + 4e-6f}, {1, 0.2f, 0.2f, 1}, false},
  };
  std::vector<PremultipliedRgba> in;
  for (const Case& c : cases) in.push_back(c.in);
  const FixedPixelsRenderer renderer(in);
  ConstantBrick brick(0.5f);
  const TransferFunction transfer({{0, 1.0f, 0.5f, 0.25f}}, {{0, 0.5f}});
  std::get<Float32Cells>(brick.brick.cells).transfer = &transfer;
  View view = headOnView(0.1);
  view.width = view.height = 8;
  RenderStats stats;
  const PartialPlane p = renderer.render(brick.brick, view, 0, {1, &stats});
  ASSERT_GE(p.pixels.size(), cases.size());
  std::uint64_t bad = 0;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    EXPECT_EQ(p.pixels[i], cases[i].out) << "case " << i;
    bad += cases[i].bad;
  }
  EXPECT_EQ(stats.nonFinitePixels, bad);
  // A negative zero stays one where another channel is clamped (as std::clamp keeps it).
  const FixedPixelsRenderer signedZero({{-0.0f, 0.3f + 4e-6f, 0.2f, 0.3f}});
  const PartialPlane z = signedZero.render(brick.brick, view, 0, {1, nullptr});
  EXPECT_EQ(z.pixels[0], (PremultipliedRgba{0, 0.3f, 0.2f, 0.3f}));
  EXPECT_TRUE(std::signbit(z.pixels[0].r));
}

TEST(RendererRegistry, UnknownNameListsKnownOnes) {
  KILN_EXPECT_THROW_WITH(createRenderer("pathtracer"), InvalidArgument, HasSubstr("'pathtracer' is unknown"),
                         HasSubstr("raycast"));
  EXPECT_THAT(rendererNames(), ::testing::Contains("raycast"));
}

TEST(RendererRequest, RejectsBadBricksNamingThem) {
  ConstantBrick slab(0.5f);
  slab.brick.id = 12;
  const View view = headOnView(0.125);
  KILN_EXPECT_THROW_WITH(createRenderer("raycast")->render(slab.brick, view), InvalidArgument,
                         HasSubstr("brick 12"), HasSubstr("transfer function"));
  slab.brick.amrFactor = 0;
  KILN_EXPECT_THROW_WITH(createRenderer("raycast")->render(slab.brick, view), InvalidArgument,
                         HasSubstr("AMR factor 0"));
}

TEST(Brick, AmrFactorScalesCells) {
  Brick b;
  b.size = {4, 4, 4};
  b.cellOrigin = {8, 0, 0};
  b.grid = {{0, 0, 0}, {1, 1, 1}};
  b.amrFactor = 2;  // refined: half-size cells
  EXPECT_EQ(b.worldBox().lo.x, 4.0);
  EXPECT_EQ(b.worldBox().hi.x, 6.0);
  b.amrFactor = -2;  // coarsened: double-size cells
  EXPECT_EQ(b.worldBox().lo.x, 16.0);
  EXPECT_EQ(b.cellSize().y, 2.0);
}

}  // namespace
}  // namespace kiln::render
