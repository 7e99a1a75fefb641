// SPDX-License-Identifier: Apache-2.0
// Visibility order checked against brute force: walking rays from the eye
// through a decomposition must meet the bricks in an order consistent with
// visibilityOrder(), for eyes outside, on a face, on a corner and inside.
#include "test_util.h"

#include <random>

#include "kiln/core/error.h"
#include "kiln/finish/composite.h"
#include "kiln/finish/visibility_order.h"
#include "kiln/jobs/decomposition.h"
#include "kiln/render/camera.h"

namespace kiln::finish {
namespace {

std::vector<Box3> unevenGridBoxes() {
  const jobs::AxisCuts cuts{{{0, 3, 4, 10}, {0, 6, 10}, {0, 1, 5, 7, 10}}};
  std::vector<Box3> boxes;
  for (const jobs::BrickExtent& e : jobs::decompose(cuts)) {
    Box3 b;
    for (int a = 0; a < 3; ++a) {
      b.lo[a] = -1 + 0.2 * static_cast<double>(e.origin[a]);
      b.hi[a] = -1 + 0.2 * static_cast<double>(e.origin[a] + e.size[a]);
    }
    boxes.push_back(b);
  }
  return boxes;
}

View viewFrom(Projection projection, Vec3 eye) {
  View v;
  v.camera.projection = projection;
  v.camera.eye = eye;
  v.camera.lookAt = {0.05, 0.02, 0.01};
  v.camera.up = {0, 0, 1};
  v.camera.verticalFovDegrees = 100;
  v.camera.orthoHeight = 3;
  v.width = v.height = 40;
  return v;
}

void expectRaysAgree(const View& view, const std::vector<Box3>& boxes) {
  const render::CameraRays rays(view);
  std::vector<PixelRect> rects;
  for (const Box3& b : boxes) rects.push_back(rays.screenRect(b));
  const std::vector<std::size_t> order = visibilityOrder(view, boxes, rects);
  ASSERT_EQ(order.size(), boxes.size());
  std::vector<std::size_t> rank(boxes.size());
  for (std::size_t i = 0; i < order.size(); ++i) rank[order[i]] = i;

  for (int y = 0; y < view.height; y += 3)
    for (int x = 0; x < view.width; x += 3) {
      const render::Ray ray = rays.throughPixel(x, y);
      std::size_t previous = SIZE_MAX;
      for (double t = 0; t < 8; t += 0.002) {
        const Vec3 p = ray.origin + t * ray.direction;
        for (std::size_t b = 0; b < boxes.size(); ++b) {
          if (!boxes[b].contains(p) || b == previous) continue;
          if (previous != SIZE_MAX) {
            EXPECT_LT(rank[previous], rank[b]) << "pixel " << x << "," << y << ": brick " << previous
                                               << " is met before brick " << b;
          }
          previous = b;
        }
      }
    }
}

TEST(VisibilityOrder, MatchesRayWalksFromOutside) {
  const auto boxes = unevenGridBoxes();
  expectRaysAgree(viewFrom(Projection::Perspective, {2.5, -3.1, 1.7}), boxes);
  expectRaysAgree(viewFrom(Projection::Perspective, {-2.2, 2.9, -2.4}), boxes);
  expectRaysAgree(viewFrom(Projection::Orthographic, {-2.2, 2.9, -2.4}), boxes);
}

TEST(VisibilityOrder, MatchesRayWalksFromInsideOnAFaceAndOnACorner) {
  const auto boxes = unevenGridBoxes();
  expectRaysAgree(viewFrom(Projection::Perspective, {0.13, 0.31, -0.27}), boxes);  // inside a brick
  expectRaysAgree(viewFrom(Projection::Perspective, {-0.4, 0.31, -0.27}), boxes);  // on a face (x = -0.4)
  expectRaysAgree(viewFrom(Projection::Perspective, {-0.4, 0.2, 0.0}), boxes);     // on a brick corner
}

TEST(VisibilityOrder, TwoBoxesFlipWithTheEye) {
  const std::vector<Box3> boxes{{{0, 0, 0}, {1, 1, 1}}, {{1, 0, 0}, {2, 1, 1}}};
  const std::vector<PixelRect> rects(2, PixelRect{0, 0, 4, 4});
  View v;
  v.camera.eye = {-3, 0.5, 0.5};
  v.camera.lookAt = {1, 0.5, 0.5};
  EXPECT_EQ(visibilityOrder(v, boxes, rects), (std::vector<std::size_t>{0, 1}));
  v.camera.eye = {5, 0.5, 0.5};
  EXPECT_EQ(visibilityOrder(v, boxes, rects), (std::vector<std::size_t>{1, 0}));
  EXPECT_EQ(occlusionBetween(v, boxes[1], boxes[0]), +1);
}

TEST(Composite, AnyGroupingOfPartialsGivesTheSameImage) {
  // Three overlapping partials with dyadic values: compositing (a over b)
  // then c, or a over (b over c), is bit-identical.
  View v;
  v.width = 8;
  v.height = 8;
  const auto partial = [](PixelRect rect, PremultipliedRgba value) {
    PartialPlane p;
    p.rect = rect;
    p.pixels.assign(static_cast<std::size_t>(rect.area()), value);
    return p;
  };
  const PartialPlane a = partial({0, 0, 6, 6}, {0.25f, 0, 0, 0.5f}), b = partial({2, 2, 8, 8}, {0, 0.5f, 0, 0.5f}),
                     c = partial({1, 3, 7, 5}, {0, 0, 0.75f, 0.75f});
  const RgbaImage sequential = compositeFrontToBack(v, {&a, &b, &c});
  // a over (b over c): composite b, c first into a partial, then put a in front.
  RgbaImage bc = compositeFrontToBack(v, {&b, &c});
  PartialPlane bcPartial = partial({0, 0, 8, 8}, {});
  bcPartial.pixels = bc.pixels;
  const RgbaImage grouped = compositeFrontToBack(v, {&a, &bcPartial});
  EXPECT_EQ(sequential.pixels, grouped.pixels);
  EXPECT_EQ(sequential.at(3, 3), (PremultipliedRgba{0.25f, 0.25f, 0.1875f, 0.9375f}));
}

}  // namespace
}  // namespace kiln::finish
