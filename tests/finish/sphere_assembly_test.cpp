// SPDX-License-Identifier: Apache-2.0
// Spherical assembly: the band (+45..-45) and both polar caps rendered from
// a centre inside the star, resampled into one 360 x 180 image, match a
// direct full-sphere render of the same star to within one bilinear
// resampling: small mean error, bounded worst pixel, and no seam at +-45.
#include "kiln_test.h"

#include <cstdio>

#include "kiln/finish/composite.h"
#include "kiln/finish/sphere.h"
#include "kiln/scenes/analytic_fields.h"
#include "kiln/render/renderer.h"

namespace kiln::finish {
using namespace kiln::scenes;
namespace {

constexpr int kGrid = 32;

RgbaImage renderFromCentre(Projection projection, int width, int height) {
  View v;
  v.id = static_cast<std::uint32_t>(projection);
  v.name = toString(projection);
  v.camera.projection = projection;
  v.camera.eye = {0.07, -0.05, 0.03};
  v.camera.lookAt = {1, 0.3, 0.1};
  v.camera.up = {0, 0, 1};
  v.width = width;
  v.height = height;
  v.step = 0.5 * 2.0 / kGrid;
  v.opacityUnitLength = 2.0 / kGrid;
  const render::TransferFunction transfer = StarField::transferFunction();
  const auto renderer = render::createRenderer("raycast");
  std::vector<PartialPlane> partials;
  const std::vector<BrickExtent> extents = decompose({{{0, 16, kGrid}, {0, kGrid}, {0, 11, kGrid}}});
  for (std::size_t b = 0; b < extents.size(); ++b) {
    const SampledBrick s = sampleBrick(StarField{0.8}, unitCubeGrid(kGrid), extents[b], 1,
                                       static_cast<std::uint32_t>(b), transfer);
    partials.push_back(renderer->render(s.brick, v));
  }
  return finish::compositeView(v, finish::MemoryFeed(partials));
}

View viewOf(Projection projection, int width, int height) {
  View v;
  v.id = static_cast<std::uint32_t>(projection);
  v.name = std::string("star-") + toString(projection);
  v.camera.projection = projection;
  v.camera.eye = {0.07, -0.05, 0.03};
  v.camera.lookAt = {1, 0.3, 0.1};
  v.width = width;
  v.height = height;
  v.step = 0.5 * 2.0 / kGrid;
  v.opacityUnitLength = 2.0 / kGrid;
  return v;
}

TEST(SphereAssembly, BandAndCapsMatchADirectFullSphereRender) {
  constexpr int W = 256, S = 200;  // sources at 1.4 degrees per pixel; the sphere at 1.8
  const View band = viewOf(Projection::LonLat, W, W / 4), north = viewOf(Projection::NorthPole, W / 4, W / 4),
             south = viewOf(Projection::SouthPole, W / 4, W / 4);
  const RgbaImage assembled =
      finish::assembleSphere(band, renderFromCentre(Projection::LonLat, W, W / 4), north,
                             renderFromCentre(Projection::NorthPole, W / 4, W / 4), south,
                             renderFromCentre(Projection::SouthPole, W / 4, W / 4), S);
  // A different size, so every pixel is resampled (at W the band's rows would copy).
  const RgbaImage direct = renderFromCentre(Projection::Sphere, S, S / 2);
  ASSERT_EQ(assembled.width, direct.width);
  ASSERT_EQ(assembled.height, direct.height);
  double sum = 0, worst = 0, seam = 0;
  int seamPixels = 0;
  double alpha = 0;
  for (int y = 0; y < S / 2; ++y)
    for (int x = 0; x < S; ++x) {
      const PremultipliedRgba a = assembled.at(x, y), d = direct.at(x, y);
      ASSERT_TRUE(isFinite(a));
      const double e = std::max({std::abs(a.r - d.r), std::abs(a.g - d.g), std::abs(a.b - d.b), std::abs(a.a - d.a)});
      sum += e;
      alpha += d.a;
      worst = std::max(worst, e);
      const double lat = 90.0 - 180.0 * (y + 0.5) / (S / 2);
      if (std::abs(std::abs(lat) - 45) < 2) seam += e, ++seamPixels;
    }
  const double mean = sum / (S * S / 2);
  std::printf("sphere assembly vs direct: mean abs error %.4f, worst %.4f, within 2 degrees of +-45: %.4f "
              "(mean alpha %.3f)\n", mean, worst, seam / seamPixels, alpha / (S * S / 2));
  EXPECT_GT(alpha / (S * S / 2), 0.2) << "the star fills the sky";
  EXPECT_LT(mean, 0.002) << "mean abs error";
  EXPECT_LT(worst, 0.02) << "worst pixel";
  EXPECT_LT(seam / seamPixels, 3 * mean + 0.001) << "the +-45 seam is no worse than elsewhere";

  // The views group themselves by centre and orientation.
  std::map<std::uint32_t, View> views{{band.id, band}, {north.id, north}, {south.id, south}};
  const std::vector<finish::SphereGroup> groups = finish::findSphereGroups(views);
  ASSERT_EQ(groups.size(), 1u);
  EXPECT_EQ(groups[0].sphere.name, "star-sphere");
  EXPECT_EQ(groups[0].sphere.height, W / 2);
  views[north.id].camera.eye.x += 0.01;  // another centre: no sphere
  EXPECT_TRUE(finish::findSphereGroups(views).empty());
}

}  // namespace
}  // namespace kiln::finish
