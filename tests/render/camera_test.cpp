// SPDX-License-Identifier: Apache-2.0
// Camera rays and screen footprints: the footprint of a box must hold every
// pixel whose ray meets the box (it may hold more).
#include <gtest/gtest.h>

#include "kiln/render/camera.h"

namespace kiln::render {
namespace {

View smallView(Projection projection, Vec3 eye) {
  View v;
  v.camera.projection = projection;
  v.camera.eye = eye;
  v.camera.lookAt = {0, 0, 0};
  v.camera.up = {0, 0, 1};
  v.camera.orthoHeight = 3;
  v.width = 64;
  v.height = 48;
  return v;
}

TEST(CameraRays, CentreRayLooksAtTarget) {
  View v = smallView(Projection::Perspective, {0, -4, 0});
  v.width = 65;
  v.height = 49;  // odd sizes have a centre pixel
  const Ray r = CameraRays(v).throughPixel(32, 24);
  EXPECT_NEAR(r.direction.y, 1.0, 1e-12);
  EXPECT_NEAR(r.direction.x, 0.0, 1e-12);
  // Row 0 is at the top: its rays point up.
  EXPECT_GT(CameraRays(v).throughPixel(32, 0).direction.z, 0);
}

TEST(CameraRays, FootprintHoldsEveryPixelThatMeetsTheBox) {
  const Box3 box{{-0.3, -0.2, 0.1}, {0.5, 0.6, 0.7}};
  for (Projection projection : {Projection::Perspective, Projection::Orthographic})
    for (Vec3 eye : {Vec3{0.3, -4, 1}, Vec3{-3, -3, -2}, Vec3{0.1, 0.1, 3}}) {
      const View v = smallView(projection, eye);
      const CameraRays rays(v);
      const PixelRect rect = rays.screenRect(box);
      int hits = 0;
      for (int y = 0; y < v.height; ++y)
        for (int x = 0; x < v.width; ++x) {
          double t0, t1;
          if (!intersect(rays.throughPixel(x, y), box, t0, t1) || t1 < 0) continue;
          ++hits;
          EXPECT_TRUE(x >= rect.x0 && x < rect.x1 && y >= rect.y0 && y < rect.y1)
              << "pixel " << x << "," << y << " outside " << toString(rect);
        }
      EXPECT_GT(hits, 0);
    }
}

TEST(CameraRays, EyeInsideTheBoxSeesTheWholeImage) {
  const View v = smallView(Projection::Perspective, {0.1, 0.2, 0.3});
  const Box3 box{{-1, -1, -1}, {1, 1, 1}};
  EXPECT_EQ(CameraRays(v).screenRect(box), (PixelRect{0, 0, 64, 48}));
}

TEST(Intersect, AxisParallelRayOnAFace) {
  const Box3 box{{0, 0, 0}, {1, 1, 1}};
  double t0, t1;
  EXPECT_TRUE(intersect({{0, 0.5, -1}, {0, 0, 1}}, box, t0, t1));  // grazes the x = 0 face
  EXPECT_DOUBLE_EQ(t0, 1.0);
  EXPECT_DOUBLE_EQ(t1, 2.0);
  EXPECT_FALSE(intersect({{-0.5, 0.5, -1}, {0, 0, 1}}, box, t0, t1));
}

}  // namespace
}  // namespace kiln::render
