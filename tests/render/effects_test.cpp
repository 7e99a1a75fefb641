// SPDX-License-Identifier: Apache-2.0
// Effects on demand and the accuracy knobs: each does what it says against a
// property (brighter where lit, faded with depth, the ray's maximum, the cut
// in the highlight colour), keeps partition invariance, and travels in the
// view record.
#include "kiln_test.h"

#include "kiln/finish/composite.h"
#include "kiln/formats/dump.h"
#include "kiln/scenes/analytic_fields.h"
#include "kiln/render/raycast.h"
#include "kiln/render/renderer.h"

namespace kiln::render {
namespace {

using kiln::testing::maxDifference;

// A soft ball: 1 at the centre, 0 at r = 0.8 and beyond.
float ball(Vec3 p) { return static_cast<float>(std::max(0.0, 1.0 - length(p) / 0.8)); }

RgbaImage renderSplit(const View& view, const scenes::AxisCuts& cuts, const scenes::ScalarField& field = ball) {
  const TransferFunction transfer({{0, 1, 0.6f, 0.2f}, {1, 1, 0.9f, 0.6f}}, {{0, 0}, {0.05f, 0}, {1, 0.5f}});
  const auto renderer = createRenderer("raycast");
  std::vector<PartialPlane> partials;
  const auto extents = scenes::decompose(cuts);
  for (std::size_t b = 0; b < extents.size(); ++b) {
    const scenes::SampledBrick s =
        scenes::sampleBrick(field, scenes::unitCubeGrid(24), extents[b], 2, static_cast<std::uint32_t>(b), transfer);
    partials.push_back(renderer->render(s.brick, view, 0, {1}));
  }
  return finish::compositeView(view, finish::MemoryFeed(partials));
}

const scenes::AxisCuts kOne{{{0, 24}, {0, 24}, {0, 24}}}, kSplit{{{0, 10, 24}, {0, 13, 24}, {0, 7, 24}}};

View front() {
  View v;
  v.camera.projection = Projection::Orthographic;
  v.camera.eye = {0, -3, 0};
  v.camera.lookAt = {0, 0, 0};
  v.camera.orthoHeight = 2;
  v.width = v.height = 32;
  v.step = 0.5 * 2.0 / 24;
  v.opacityUnitLength = 2.0 / 24;
  return v;
}

float meanRed(const RgbaImage& image, int x0, int x1) {
  double sum = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = x0; x < x1; ++x) sum += image.at(x, y).r;
  return static_cast<float>(sum / ((x1 - x0) * image.height));
}

TEST(Effects, AFixedLightBrightensTheLitSideAndAmbientOnlyChangesNothing) {
  View lit = front();
  lit.effects.shading = true;
  lit.effects.headlight = false;
  lit.effects.lightDirection = {1, 0, 0};  // from +x: the right half of the image
  const RgbaImage image = renderSplit(lit, kOne);
  EXPECT_GT(meanRed(image, 16, 32), 1.5f * meanRed(image, 0, 16));
  View flat = front();
  flat.effects.shading = true;
  flat.effects.ambient = 1, flat.effects.diffuse = 0, flat.effects.specular = 0;
  EXPECT_LE(maxDifference(renderSplit(flat, kOne), renderSplit(front(), kOne)), 2e-4f) << "ambient 1 is unshaded";
  EXPECT_LE(maxDifference(renderSplit(lit, kOne), renderSplit(lit, kSplit)), 2.0f / 255) << "partition invariance";
}

TEST(Effects, DepthCueFadesColourNotOpacity) {
  View cue = front();
  cue.effects.depthCue = 1;
  cue.effects.cueNear = 2.2, cue.effects.cueFar = 3.8;
  const RgbaImage plain = renderSplit(front(), kOne), faded = renderSplit(cue, kOne);
  const PremultipliedRgba p = plain.at(16, 16), f = faded.at(16, 16);
  EXPECT_NEAR(f.a, p.a, 1e-6f);
  EXPECT_LT(f.r, 0.8f * p.r);
  EXPECT_GT(f.r, 0.2f * p.r);
  EXPECT_LE(maxDifference(faded, renderSplit(cue, kSplit)), 1.0f / 255);
}

TEST(Effects, DepthCueAndMaximumIntensityInThePacketsEqualTheScalarLoop) {
  const TransferFunction transfer = scenes::StarField::transferFunction();
  const scenes::SampledBrick s =
      scenes::sampleBrick(scenes::StarField{0.3}, scenes::unitCubeGrid(24), {{0, 0, 0}, {24, 24, 24}}, 1, 0, transfer);
  View v = front();
  v.camera.projection = Projection::Perspective;
  v.camera.eye = {1.2, -2.6, 1.4};
  v.width = v.height = 40;
  v.effects.depthCue = 0.8f, v.effects.cueNear = 2.0, v.effects.cueFar = 4.5;
  const auto renderer = createRaycastRenderer(), scalarLoop = createRaycastRenderer({.packets = false});
  const PartialPlane a = renderer->render(s.brick, v, 0, {1}), b = scalarLoop->render(s.brick, v, 0, {1});
  float worst = 0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i)
    worst = std::max({worst, std::abs(a.pixels[i].r - b.pixels[i].r), std::abs(a.pixels[i].a - b.pixels[i].a)});
  EXPECT_LE(worst, 2e-4f);
  View plain = v;
  plain.effects.depthCue = 0;
  EXPECT_LT(a.at(20, 20).r, 0.9f * renderer->render(s.brick, plain, 0, {1}).at(20, 20).r) << "the cue fades";
  View mip = plain;
  mip.effects.maximumIntensity = true;
  const PartialPlane m = renderer->render(s.brick, mip, 0, {1}), n = scalarLoop->render(s.brick, mip, 0, {1});
  float mipWorst = 0;
  for (std::size_t i = 0; i < m.pixels.size(); ++i) mipWorst = std::max(mipWorst, std::abs(m.pixels[i].r - n.pixels[i].r));
  EXPECT_LE(mipWorst, 1e-5f);
  EXPECT_GT(m.at(20, 20).r, 0.5f);
}

TEST(Effects, MaximumIntensityIsTheRaysBrightestValueAcrossAnySplit) {
  View mip = front();
  mip.effects.maximumIntensity = true;
  const RgbaImage one = renderSplit(mip, kOne), split = renderSplit(mip, kSplit);
  // The centre ray passes the ball's centre (value 1, sampled on cells: ~0.96).
  EXPECT_GT(one.at(16, 16).r, 0.9f);
  EXPECT_EQ(one.at(16, 16).r, one.at(16, 16).a);  // grey, premultiplied
  EXPECT_EQ(one.at(0, 0).a, 0.0f);                // misses the ball
  EXPECT_LE(maxDifference(one, split), 1e-6f) << "max needs no order: every split is exact";
}

TEST(Effects, TheClipPlaneHighlightColoursTheCut) {
  View cut = front();
  cut.halfSpaces = {{{0, 1, 0}, {0, 0, 0}}};  // the half towards the eye removed
  cut.effects.highlightWidth = 0.05;
  cut.effects.highlight = {0, 0, 0.8f, 0.8f};  // blue
  const RgbaImage image = renderSplit(cut, kOne);
  View plainCut = cut;
  plainCut.effects.highlightWidth = 0;
  const PremultipliedRgba lit = image.at(16, 16), plain = renderSplit(plainCut, kOne).at(16, 16);
  // The material's own colour is orange (b < r); on the cut it turns blue.
  EXPECT_LT(plain.b, 0.7f * plain.r);
  EXPECT_GT(lit.b - lit.r, plain.b - plain.r + 0.2f) << "the cut face shows blue";
  EXPECT_LE(maxDifference(image, renderSplit(cut, kSplit)), 1.0f / 255);
}

TEST(Effects, ReconstructionsAgreeOnSmoothFieldsAndOpacityCorrectionOffIsWrongOffUnitSteps) {
  View v = front();
  const RgbaImage trilinear = renderSplit(v, kOne);
  v.reconstruction = Reconstruction::CubicBSpline;
  const RgbaImage cubic = renderSplit(v, kOne);
  EXPECT_LE(maxDifference(cubic, trilinear), 0.03f);
  // The B-spline approximates rather than interpolates: it lowers the ball's
  // peak, so the two differ measurably (a fall-back to trilinear would not).
  EXPECT_GT(maxDifference(cubic, trilinear), 1e-3f);
  EXPECT_LE(maxDifference(cubic, renderSplit(v, kSplit)), 1.0f / 255) << "two ghost layers";
  v.reconstruction = Reconstruction::Nearest;  // blocky: a cell's value jumps at its faces
  const RgbaImage nearest = renderSplit(v, kOne);
  EXPECT_LE(maxDifference(nearest, trilinear), 0.2f);
  EXPECT_GT(maxDifference(nearest, trilinear), 1e-3f);
  EXPECT_LE(maxDifference(renderSplit(v, kOne), renderSplit(v, kSplit)), 1.0f / 255);
  View off = front();
  off.opacityCorrection = false;  // half-cell steps with per-cell alphas: too opaque
  const float centreAlpha = trilinear.at(16, 16).a, edge = trilinear.at(16, 6).a;
  EXPECT_GT(renderSplit(off, kOne).at(16, 6).a, edge + 0.5f * edge * (1 - edge));
  EXPECT_GE(renderSplit(off, kOne).at(16, 16).a, centreAlpha);
}

TEST(Effects, TheyTravelInTheViewRecord) {
  View v = front();
  v.reconstruction = Reconstruction::CubicBSpline;
  v.opacityCorrection = false;
  v.effects.shading = true, v.effects.headlight = false, v.effects.lightDirection = {1, 2, 3};
  v.effects.depthCue = 0.4f, v.effects.cueNear = 1, v.effects.cueFar = 5;
  v.effects.maximumIntensity = true, v.effects.highlightWidth = 0.1, v.effects.highlight = {0.1f, 0.2f, 0.3f, 0.4f};
  v.maxError = 2e-3;
  formats::DumpContents c;
  c.views = {v};
  View pre = front();
  pre.id = 1;
  pre.integration = Integration::PreIntegrated;
  c.views.push_back(pre);
  const formats::DumpContents back = formats::decodeDump(formats::encodeDump(c), "effects");
  EXPECT_EQ(back.views.front(), v);
  EXPECT_EQ(back.views.back(), pre);
}

}  // namespace
}  // namespace kiln::render
