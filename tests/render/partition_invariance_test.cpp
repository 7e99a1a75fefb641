// SPDX-License-Identifier: Apache-2.0
// Partition invariance: the finished image of a 1x1x1 split equals that of
// several uneven and AMR splits within 1/255 per channel, for every camera:
// perspective outside and inside, orthographic, lon/lat and both polar caps
// from a centre inside the volume, a stereo eye with its near sphere, a
// clipped hemisphere, and a shell layer; pre-integrated views too.
#include "kiln_test.h"

#include <limits>

#include <fmt/format.h>

#include "kiln/finish/composite.h"
#include "kiln/finish/finish_span.h"
#include "kiln/scenes/analytic_fields.h"
#include "kiln/render/raycast.h"
#include "kiln/render/renderer.h"
#include "kiln/render/sample_lattice.h"
#include "kiln/core/view.h"

namespace kiln::render {
using namespace kiln::scenes;
namespace {

constexpr int kGrid = 24;

// Renders every brick of the split in memory (no files) and finishes the view
// (the given shell layer of it).
RgbaImage renderSplit(const View& view, const AxisCuts& cuts, std::uint32_t layer = 0,
                      const ScalarField& field = StarField{1.3}) {
  const render::TransferFunction transfer = StarField::transferFunction();
  const render::GridFrame grid = unitCubeGrid(kGrid);
  const auto renderer = render::createRenderer("raycast");
  std::vector<PartialPlane> partials;
  const std::vector<BrickExtent> extents = decompose(cuts);
  for (std::size_t b = 0; b < extents.size(); ++b) {
    const SampledBrick sampled = sampleBrick(field, grid, extents[b], 1, static_cast<std::uint32_t>(b), transfer);
    partials.push_back(renderer->render(sampled.brick, view, layer));
  }
  return finish::finishView(view, partials);
}

View makeView(const std::string& name, Projection projection, Vec3 eye, Vec3 lookAt, int width = 48, int height = 40) {
  View v;
  v.name = name;
  v.camera.projection = projection;
  v.camera.eye = eye;
  v.camera.lookAt = lookAt;
  v.camera.up = {0, 0, 1};
  v.camera.verticalFovDegrees = name == "inside" ? 90 : 35;
  v.camera.orthoHeight = 2.4;
  v.width = width;
  v.height = height;
  v.step = 0.5 * 2.0 / kGrid;
  v.opacityUnitLength = 2.0 / kGrid;
  return v;
}

struct Split {
  std::string name;
  AxisCuts cuts;
};

// A refined brick (AMR factor 2) covers the octant x, y, z >= 0 with cells
// half the size, and a coarsened one (factor -2) the octant x, y, z < 0 with
// cells twice the size, sampled from the same field: what an AMR solver holds.
RgbaImage renderAmr(const View& view, const ScalarField& field) {
  const render::TransferFunction transfer = StarField::transferFunction();
  const render::GridFrame grid = unitCubeGrid(kGrid);
  const auto renderer = render::createRenderer("raycast");
  std::vector<PartialPlane> partials;
  std::uint32_t id = 0;
  const int h = kGrid / 2;
  for (const BrickExtent& e : decompose({{{0, h, kGrid}, {0, h, kGrid}, {0, h, kGrid}}})) {
    const bool refined = e.origin[0] == h && e.origin[1] == h && e.origin[2] == h;
    const bool coarsened = e.origin[0] == 0 && e.origin[1] == 0 && e.origin[2] == 0;
    BrickExtent own = e;
    render::GridFrame g = grid;
    if (refined)  // in its own (half-size) cells, on a grid of half-size cells
      for (int a = 0; a < 3; ++a) own.origin[a] *= 2, own.size[a] *= 2, g.cellSize[a] /= 2;
    if (coarsened)  // in its own (double-size) cells
      for (int a = 0; a < 3; ++a) own.origin[a] /= 2, own.size[a] /= 2, g.cellSize[a] *= 2;
    SampledBrick b = sampleBrick(field, g, own, 1, id++, transfer);
    if (refined || coarsened) {
      b.brick.grid = grid;
      b.brick.amrFactor = refined ? 2 : -2;
    }
    partials.push_back(renderer->render(b.brick, view));
  }
  return finish::finishView(view, partials);
}

// The partials of every brick of a split, composited without a background.
RgbaImage compositeSplit(const View& view, const AxisCuts& cuts, const ScalarField& field,
                         const render::TransferFunction& transfer) {
  const auto renderer = render::createRenderer("raycast");
  std::vector<PartialPlane> partials;
  const std::vector<BrickExtent> extents = decompose(cuts);
  for (std::size_t b = 0; b < extents.size(); ++b) {
    const SampledBrick sampled = sampleBrick(field, unitCubeGrid(kGrid), extents[b], 1, static_cast<std::uint32_t>(b), transfer);
    partials.push_back(renderer->render(sampled.brick, view));
  }
  return finish::compositeView(view, finish::MemoryFeed(partials));
}

TEST(EarlyTermination, AlphaIsTheSameForEverySplitAndColourStaysWithinTheThreshold) {
  // The eye inside the star, rays ending at 0.99 opacity in one brick or
  // another: a terminated ray is opaque whatever the split, and its colour
  // differs by at most what the threshold leaves out.
  View v = makeView("inside", Projection::Perspective, {0.05, -0.1, 0.02}, {0.5, 0.6, 0.3});
  v.earlyTermination = 0.99;
  v.opacityUnitLength = 0.5 * 2.0 / kGrid;  // thick enough that most rays terminate
  const StarField field{1.3};
  const render::TransferFunction dense({{0, 0.9f, 0.4f, 0.1f}, {1, 1, 1, 0.8f}}, {{0, 0.15f}, {1, 0.6f}});
  const RgbaImage one = compositeSplit(v, {{{0, kGrid}, {0, kGrid}, {0, kGrid}}}, field, dense);
  const RgbaImage split = compositeSplit(v, {evenCuts(kGrid, 3), evenCuts(kGrid, 2), evenCuts(kGrid, 5)}, field, dense);
  ASSERT_EQ(one.pixels.size(), split.pixels.size());
  std::size_t opaque = 0;
  float alpha = 0, colour = 0;
  for (std::size_t i = 0; i < one.pixels.size(); ++i) {
    const PremultipliedRgba &p = one.pixels[i], &q = split.pixels[i];
    opaque += p.a == 1.0f;
    alpha = std::max(alpha, std::abs(p.a - q.a));
    colour = std::max({colour, std::abs(p.r - q.r), std::abs(p.g - q.g), std::abs(p.b - q.b)});
  }
  EXPECT_GT(opaque, one.pixels.size() / 4) << "too few rays terminate for the test to mean anything";
  EXPECT_LE(alpha, 1e-5f) << "alpha must not depend on the split";
  EXPECT_LE(colour, 0.01f + 1e-5f) << "colour within 1 - threshold";
}

class PartitionInvariance : public ::testing::TestWithParam<View> {};

TEST_P(PartitionInvariance, UnevenSplitsMatchOneBrick) {
  const View& view = GetParam();
  const RgbaImage whole = renderSplit(view, {{{0, kGrid}, {0, kGrid}, {0, kGrid}}});
  // The image must show something, or the comparison proves nothing.
  float maxAlpha = 0;
  for (const auto& p : whole.pixels) maxAlpha = std::max(maxAlpha, p.r);
  ASSERT_GT(maxAlpha, 0.3f);

  const std::vector<Split> splits{
      {"2x2x2", {evenCuts(kGrid, 2), evenCuts(kGrid, 2), evenCuts(kGrid, 2)}},
      {"3x1x5 uneven", {evenCuts(kGrid, 3), evenCuts(kGrid, 1), evenCuts(kGrid, 5)}},
      {"ragged", {{{0, 1, 11, 12, 24}, {0, 7, 24}, {0, 13, 23, 24}}}},
      {"slabs of one cell in x", {{{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 24}, {0, 24}, {0, 24}}}},
  };
  const std::uint32_t layer = layerCount(view) > 1 ? 1 : 0;
  const RgbaImage reference = layer ? renderSplit(view, {{{0, kGrid}, {0, kGrid}, {0, kGrid}}}, layer) : whole;
  for (const Split& split : splits) {
    const RgbaImage parts = renderSplit(view, split.cuts, layer);
    EXPECT_LE(kiln::testing::maxDifference(reference, parts), 1.0f / 255) << view.name << ", split " << split.name;
  }
}

// Trilinear reconstruction reproduces a linear field exactly at any cell
// size, so with one the AMR split must match one uniform brick within 1/255:
// any gap, overlap or misplaced refined brick would show.
TEST_P(PartitionInvariance, AmrSplitMatchesOneBrick) {
  const View& view = GetParam();
  const ScalarField linear = [](Vec3 p) { return static_cast<float>(0.55 + 0.2 * p.x + 0.15 * p.y - 0.1 * p.z); };
  const std::uint32_t layer = layerCount(view) > 1 ? 1 : 0;
  View single = view;
  if (layer) {  // the AMR renderer draws layer 0 of a layered view: compare like with like
    single.shellRadii.clear();
    single.sphereClip.innerRadius = view.shellRadii[0];
    single.sphereClip.outerRadius = view.shellRadii[1];
  }
  const RgbaImage uniform = renderSplit(single, {{{0, kGrid}, {0, kGrid}, {0, kGrid}}}, 0, linear);
  const RgbaImage amr = renderAmr(single, linear);
  EXPECT_LE(kiln::testing::maxDifference(uniform, amr), 1.0f / 255) << view.name << ", AMR split";
}

std::vector<View> cameras() {
  std::vector<View> v{makeView("perspective", Projection::Perspective, {1.4, -3.2, 1.1}, {0, 0, 0}),
                      makeView("orthographic", Projection::Orthographic, {-2.0, -1.5, 2.5}, {0, 0, 0}),
                      makeView("inside", Projection::Perspective, {0.12, -0.31, 0.07}, {0.5, 0.6, 0.2}),
                      makeView("onBrickFace", Projection::Perspective, {0.0, -0.31, 0.07}, {0.5, 0.6, 0.2}),
                      makeView("lonlat", Projection::LonLat, {0.11, -0.07, 0.05}, {1, 0.2, 0}, 64, 16),
                      makeView("northPole", Projection::NorthPole, {0.11, -0.07, 0.05}, {1, 0.2, 0}, 32, 32),
                      makeView("southPole", Projection::SouthPole, {0.11, -0.07, 0.05}, {1, 0.2, 0}, 32, 32)};
  View hemisphere = makeView("hemisphere", Projection::Perspective, {1.4, -3.2, 1.1}, {0, 0, 0});
  hemisphere.halfSpaces = {{{0, 0, 1}, {0, 0, 0.05}}};
  v.push_back(hemisphere);
  View eye = makeView("stereo", Projection::Perspective, {1.4, -3.2, 1.1}, {0, 0, 0});
  View left = stereoPair(eye, 0.2, 3.6, 3.0).first;
  left.name = "stereoLeft";
  v.push_back(left);
  View shells = makeView("shellLayer", Projection::LonLat, {0.11, -0.07, 0.05}, {1, 0.2, 0}, 64, 16);
  shells.sphereClip.centre = shells.camera.eye;
  shells.shellRadii = {0.2, 0.45, 0.8};
  v.push_back(shells);
  // Pre-integrated steps read their back end past a brick's last sample (in
  // the ghost cells): any split must still give one brick's image.
  for (const View& base : {v[0], v[2], shells}) {
    View pre = base;
    pre.name = base.name + "PreIntegrated";
    pre.integration = Integration::PreIntegrated;
    v.push_back(pre);
  }
  return v;
}

INSTANTIATE_TEST_SUITE_P(Cameras, PartitionInvariance, ::testing::ValuesIn(cameras()),
                         [](const ::testing::TestParamInfo<View>& param) { return param.param.name; });

// The layers of a shell view, composited inner to outer, are the view
// clipped to the whole shell range.
TEST(ShellLayers, CompositeToTheWholeShell) {
  View layered = makeView("shells", Projection::LonLat, {0.11, -0.07, 0.05}, {1, 0.2, 0}, 64, 16);
  layered.sphereClip.centre = layered.camera.eye;
  layered.shellRadii = {0.1, 0.3, 0.5, 0.9};
  layered.earlyTermination = 1.0;
  View whole = layered;
  whole.shellRadii.clear();
  whole.sphereClip.innerRadius = 0.1;
  whole.sphereClip.outerRadius = 0.9;
  const AxisCuts cuts{evenCuts(kGrid, 2), evenCuts(kGrid, 2), evenCuts(kGrid, 1)};
  RgbaImage composite(layered.width, layered.height);
  for (std::uint32_t layer = 0; layer < 3; ++layer) {
    // finishView puts the layer over an opaque background: undo that by
    // using a transparent one for the layers.
    View transparent = layered;
    transparent.background = {0, 0, 0, 0};
    const RgbaImage img = renderSplit(transparent, cuts, layer);
    for (std::size_t i = 0; i < img.pixels.size(); ++i) composite.pixels[i] = over(composite.pixels[i], img.pixels[i]);
  }
  whole.background = {0, 0, 0, 0};
  EXPECT_LE(kiln::testing::maxDifference(composite, renderSplit(whole, cuts)), 5e-5f);  // float reassociation
}

// Planning every layer of a ray at once gives each layer's runs exactly as
// planning it alone does: for rays from the shells' centre (whose spheres are
// solved once per view, and without a half-space their runs too) and from
// elsewhere, with the sphere clip cutting into the shells, near/far with
// and without a half-space, on a lattice and off it.
TEST(ShellLayers, AllLayersPlannedAtOnceEqualEachLayerAlone) {
  View view = makeView("shells", Projection::LonLat, {0.11, -0.07, 0.05}, {1, 0.2, 0}, 32, 16);
  view.sphereClip.centre = view.camera.eye;
  view.shellRadii = {0, 0.05, 0.2, 0.35, 0.5, 0.65, 0.8, 1.0, 1.5};
  view.step = 0.013;
  View clipped = view;
  clipped.sphereClip.innerRadius = 0.3, clipped.sphereClip.outerRadius = 0.9;
  clipped.nearDistance = 0.12, clipped.farDistance = 1.2;
  // Without the half-space, a ray from the centre takes the runs solved once per view.
  View nearFar = clipped;
  clipped.halfSpaces = {{{0, 1, 0}, {0, -0.2, 0}}};
  // Bounds 2^62 steps away and more (an outer radius of 1e18, a far plane)
  // saturate instead of searching for ever.
  View huge = view;
  huge.shellRadii = {0, 0.05, 0.2, 0.35, 0.5, 0.65, 0.8, 1.0, 1e18};
  huge.farDistance = 10;
  std::vector<SampleRuns> runs(view.shellRadii.size() - 1);
  int fromCentre = 0, compared = 0, sampled = 0;
  for (const View* v : {&view, &clipped, &nearFar, &huge}) {
    const LayeredSampleRuns layered(*v);
    const CameraRays rays(*v);
    for (const Vec3 shift : {Vec3{0, 0, 0}, Vec3{0.03, -0.2, 0.4}, Vec3{0, 0, 0.5 * 0.013}}) {
      for (int y = 0; y < v->height; ++y)
        for (int x = 0; x < v->width; ++x) {
          Ray ray = rays.throughPixel(x, y);
          ray.origin = ray.origin + shift;  // off the centre: solved per ray
          fromCentre += ray.origin == v->sphereClip.centre;
          const OwnedRange owned = ownedRange(ray, {{-1, -1, -1}, {1, 1, 1}}, v->step);
          layered(ray, owned, runs);
          for (std::uint32_t layer = 0; layer < runs.size(); ++layer) {
            const SampleRuns one = layerSampleRuns(ray, *v, layer, owned);
            ASSERT_EQ(runs[layer].count, one.count) << "layer " << layer << " pixel " << x << "," << y;
            for (int i = 0; i < one.count; ++i) {
              EXPECT_EQ(runs[layer].first[i], one.first[i]) << "layer " << layer << " pixel " << x << "," << y;
              EXPECT_EQ(runs[layer].last[i], one.last[i]) << "layer " << layer << " pixel " << x << "," << y;
            }
            ++compared, sampled += one.count;
          }
        }
    }
  }
  EXPECT_EQ(fromCentre, 4 * 32 * 16);  // the cached paths were taken
  EXPECT_GT(sampled, compared / 2);    // most layers have samples to compare
}

// A layer clipped by near and far alone takes lattice indices solved once
// per view (LayeredSampleRuns) or per ray without a clip (layerSampleRuns):
// both must be what the general clip gives. A half-space holding the whole
// domain sends the same view through the general clip.
TEST(SampleLattice, NearAndFarAloneGiveTheRunsOfTheGeneralClip) {
  View base = makeView("near-far", Projection::Perspective, {0.3, -2.6, 0.9}, {0, 0, 0}, 40, 30);
  base.step = 0.013;
  int sampled = 0;
  for (const auto& [nearT, farT] : {std::pair{0.0, Box3::kInf}, {2.1, 3.0}, {20 * 0.013, 180 * 0.013}, {2.5, 2.5}, {3.1, 2.0}}) {
    View v = base;
    v.nearDistance = nearT, v.farDistance = farT;
    View general = v;
    general.halfSpaces = {{{0, 0, 1}, {0, 0, -100}}};  // the whole domain, and far beyond
    const LayeredSampleRuns layered(v);
    const CameraRays rays(v);
    for (int y = 0; y < v.height; ++y)
      for (int x = 0; x < v.width; ++x) {
        const Ray ray = rays.throughPixel(x, y);
        const OwnedRange owned = ownedRange(ray, {{-1, -1, -1}, {1, 1, 1}}, v.step);
        const SampleRuns expected = layerSampleRuns(ray, general, 0, owned);
        for (const SampleRuns& got : {layerSampleRuns(ray, v, 0, owned), layered(ray, owned, 0u)}) {
          ASSERT_EQ(got.count, expected.count) << "near " << nearT << " far " << farT << " pixel " << x << "," << y;
          for (int i = 0; i < got.count; ++i) {
            EXPECT_EQ(got.first[i], expected.first[i]) << "near " << nearT << " pixel " << x << "," << y;
            EXPECT_EQ(got.last[i], expected.last[i]) << "far " << farT << " pixel " << x << "," << y;
          }
        }
        sampled += expected.count;
      }
  }
  EXPECT_GT(sampled, 40 * 30);  // most rays cross the domain in the open views
}

RgbaImage asImage(const PartialPlane& p) {
  RgbaImage image(p.rect.width(), p.rect.height());
  image.pixels = p.pixels;
  return image;
}

// renderLayers marches each ray once across every shell; each layer must be
// what rendering that layer alone gives, and what a view without layers
// clipped to that shell gives: exactly for the scalar loop and stretched
// axes (they march layer by layer), within float rounding for the packets
// (one run across all layers: its sample positions are stepped from the
// first layer's start, not recomputed at each layer's; measured 1.6e-5, well
// below one sample's weight, which a sample given to the wrong layer would show).
TEST(ShellLayers, OneMarchOverEveryLayerEqualsOneLayerAtATime) {
  View thin = makeView("shells", Projection::LonLat, {0.11, -0.07, 0.05}, {1, 0.2, 0}, 64, 16);
  thin.sphereClip.centre = thin.camera.eye;
  // 0.2 .. 0.2004 is thinner than a step: most rays have no sample in it (a layer jumped over).
  thin.shellRadii = {0.05, 0.2, 0.2004, 0.35, 0.5, 0.65, 0.8, 1.0, 1.5};
  // And dense enough that rays turn opaque inside shells: the rest of such a
  // shell is hidden, and the next shell starts at its outer radius.
  View dense = thin;
  dense.opacityUnitLength /= 40;
  const render::TransferFunction transfer = StarField::transferFunction();
  const SampledBrick sampled = sampleBrick(StarField{1.3}, unitCubeGrid(kGrid), {{4, 2, 0}, {20, 24, 17}}, 1, 7, transfer);
  std::vector<double> faces(static_cast<std::size_t>(sampled.brick.allocatedSize()[2] + 1));
  for (std::size_t i = 0; i < faces.size(); ++i)
    faces[i] = -1 + 2.0 * (static_cast<double>(i) - 1) / kGrid * (1 + 0.01 * static_cast<double>(i));
  render::Brick stretched = sampled.brick;
  stretched.coordinates[2] = faces.data();
  // NaN cells: the packets hand such lanes to the scalar loop, layer by layer.
  SampledBrick withNan = sampleBrick(StarField{1.3}, unitCubeGrid(kGrid), {{4, 2, 0}, {20, 24, 17}}, 1, 7, transfer);
  for (std::size_t i = 0; i < withNan.cells.size(); i += 97) withNan.cells[i] = std::numeric_limits<float>::quiet_NaN();
  // The packets on every vector target this CPU has, then the scalar loop.
  std::vector<std::string> targets = render::raycastPacketTargets();
  targets.push_back("scalar");
  for (const View* shells : {&thin, &dense})
  for (const std::string& target : targets)
    for (const render::Brick* brick : std::initializer_list<const render::Brick*>{&sampled.brick, &stretched, &withNan.brick}) {
      const View& view = *shells;
      const bool packets = target != "scalar";
      if (packets) {
        ASSERT_TRUE(render::useRaycastPacketTarget(target)) << target;
      }
      const auto renderer = render::createRaycastRenderer({packets});
      const std::vector<PartialPlane> all = renderer->renderLayers(*brick, view);
      ASSERT_EQ(all.size(), view.shellRadii.size() - 1);
      const auto prepared = renderer->prepare(*brick, view);
      float brightest = 0;
      for (std::uint32_t layer = 0; layer < all.size(); ++layer) {
        const std::string what = fmt::format("{} layer {}, {}{}", shells == &dense ? "dense" : "thin", layer, target,
                                             brick == &stretched ? ", stretched" : brick == &withNan.brick ? ", NaN cells" : "");
        const PartialPlane one = renderer->render(*prepared, layer);
        View shell = view;
        shell.shellRadii.clear();
        shell.sphereClip.innerRadius = view.shellRadii[layer], shell.sphereClip.outerRadius = view.shellRadii[layer + 1];
        const PartialPlane clipped = renderer->render(*brick, shell);
        EXPECT_EQ(all[layer].layer, layer);
        EXPECT_EQ(all[layer].rect, one.rect);
        EXPECT_EQ(one.pixels, clipped.pixels) << what << ": one layer against the clipped view";
        if (packets && brick != &stretched) {
          // The fused march places samples from its run's start, one layer from
          // its own: rounding apart, which the dense view's steep opacity
          // magnifies (1.1-2.1e-4 measured, with or without the vector hand-over).
          EXPECT_LE(kiln::testing::maxDifference(asImage(all[layer]), asImage(one)), shells == &dense ? 5e-4f : 1e-4f)
              << what;
        } else {
          EXPECT_EQ(all[layer].pixels, one.pixels) << what;
        }
        for (const PremultipliedRgba& p : one.pixels) brightest = std::max(brightest, p.a);
      }
      EXPECT_GT(brightest, 0.1f);  // the shells hold something to compare
    }
  render::useRaycastPacketTarget("");
}

}  // namespace
}  // namespace kiln::render
