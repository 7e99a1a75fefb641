// SPDX-License-Identifier: Apache-2.0
// Partition invariance: the finished image of a 1x1x1 split equals that of
// several uneven splits within 1/255 per channel, for a perspective camera
// outside, an orthographic camera, and a perspective eye inside the volume.
#include "test_util.h"

#include <fmt/format.h>

#include "kiln/finish/finish_span.h"
#include "kiln/jobs/analytic_fields.h"
#include "kiln/render/renderer.h"

namespace kiln::jobs {
namespace {

constexpr int kGrid = 24;

// Renders every brick of the split in memory (no files) and finishes the view.
RgbaImage renderSplit(const View& view, const AxisCuts& cuts) {
  const StarField field{1.3};
  const render::TransferFunction transfer = StarField::transferFunction();
  const render::GridFrame grid = unitCubeGrid(kGrid);
  const auto renderer = render::createRenderer("raycast");
  std::vector<PartialPlane> partials;
  const std::vector<BrickExtent> extents = decompose(cuts);
  for (std::size_t b = 0; b < extents.size(); ++b) {
    const SampledBrick sampled = sampleBrick(field, grid, extents[b], 1, static_cast<std::uint32_t>(b), transfer);
    partials.push_back(renderer->render({sampled.brick, view}));
  }
  return finish::finishView(view, partials);
}

View makeView(const std::string& name, Projection projection, Vec3 eye, Vec3 lookAt) {
  View v;
  v.name = name;
  v.camera.projection = projection;
  v.camera.eye = eye;
  v.camera.lookAt = lookAt;
  v.camera.up = {0, 0, 1};
  v.camera.verticalFovDegrees = name == "inside" ? 90 : 35;
  v.camera.orthoHeight = 2.4;
  v.width = 48;
  v.height = 40;
  v.step = 0.5 * 2.0 / kGrid;
  v.opacityUnitLength = 2.0 / kGrid;
  return v;
}

struct Split {
  std::string name;
  AxisCuts cuts;
};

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
  for (const Split& split : splits) {
    const RgbaImage parts = renderSplit(view, split.cuts);
    EXPECT_LE(kiln::testing::maxChannelDifference(whole, parts), 1.0f / 255) << view.name << ", split " << split.name;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Cameras, PartitionInvariance,
    ::testing::Values(makeView("perspective", Projection::Perspective, {1.4, -3.2, 1.1}, {0, 0, 0}),
                      makeView("orthographic", Projection::Orthographic, {-2.0, -1.5, 2.5}, {0, 0, 0}),
                      makeView("inside", Projection::Perspective, {0.12, -0.31, 0.07}, {0.5, 0.6, 0.2})),
    [](const ::testing::TestParamInfo<View>& param) { return param.param.name; });

}  // namespace
}  // namespace kiln::jobs
