// SPDX-License-Identifier: Apache-2.0
// Camera rays and screen footprints: the footprint of a box must hold every
// pixel whose ray meets the box (it may hold more).
#include <algorithm>

#include <gtest/gtest.h>

#include "kiln/core/camera_rays.h"

namespace kiln {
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

// A row of rays at once is bit for bit each pixel's ray, for every projection.
TEST(CameraRays, ARowOfRaysIsEachPixelsRayBitForBit) {
  for (const Projection projection : {Projection::Perspective, Projection::Orthographic, Projection::LonLat,
                                      Projection::Sphere, Projection::NorthPole, Projection::SouthPole}) {
    const View v = smallView(projection, {0.7, -3.1, 1.3});
    const CameraRays rays(v);
    Ray row[8];
    for (int y = 0; y < v.height; ++y)
      for (int x0 = 0; x0 < v.width; x0 += 5) {
        const int count = std::min(8, v.width - x0);
        rays.throughRow(x0, y, count, row);
        for (int i = 0; i < count; ++i) {
          const Ray one = rays.throughPixel(x0 + i, y);
          ASSERT_EQ(row[i].origin, one.origin) << "projection " << static_cast<int>(projection) << " pixel " << x0 + i << "," << y;
          ASSERT_EQ(row[i].direction, one.direction) << "projection " << static_cast<int>(projection) << " pixel " << x0 + i << "," << y;
        }
      }
  }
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
}  // namespace kiln

namespace kiln {
namespace {

View fromCentre(Projection projection, int w, int h) {
  View v;
  v.camera.projection = projection;
  v.camera.eye = {0.1, 0.2, 0.3};
  v.camera.lookAt = {1.1, 0.2, 0.3};  // longitude 0 along +x
  v.camera.up = {0, 0, 1};            // north along +z
  v.width = w;
  v.height = h;
  return v;
}

TEST(CameraRays, LonLatBandCoversLongitudesAndLatitudes) {
  const View v = fromCentre(Projection::LonLat, 360, 90);  // one degree per pixel
  const CameraRays rays(v);
  // Pixel centres at lon -179.5 + x, lat 44.5 - y.
  const Ray east = rays.throughPixel(269, 44);  // lon 89.5, lat 0.5
  EXPECT_NEAR(east.direction.y, std::cos(0.5 * M_PI / 180) * std::sin(89.5 * M_PI / 180), 1e-12);
  EXPECT_NEAR(east.direction.z, std::sin(0.5 * M_PI / 180), 1e-12);
  const Ray top = rays.throughPixel(180, 0);  // lon 0.5, lat 44.5
  EXPECT_NEAR(std::asin(top.direction.z) * 180 / M_PI, 44.5, 1e-9);
  EXPECT_EQ(rays.throughPixel(0, 0).origin, v.camera.eye);
  EXPECT_EQ(rays.screenRect({{0, 0, 0}, {1, 1, 1}}), (PixelRect{0, 0, 360, 90}));
}

TEST(CameraRays, PolarCapsLookAtTheirPoles) {
  for (Projection p : {Projection::NorthPole, Projection::SouthPole}) {
    View v = fromCentre(p, 65, 65);
    const CameraRays rays(v);
    const double z = rays.throughPixel(32, 32).direction.z;  // the centre pixel
    EXPECT_NEAR(z, p == Projection::NorthPole ? 1.0 : -1.0, 1e-12);
    // Mid-edge pixels sit near colatitude 45 degrees.
    const double edge = std::abs(rays.throughPixel(64, 32).direction.z);
    EXPECT_NEAR(std::acos(edge) * 180 / M_PI, 45.0 * 64.0 / 65.0, 0.5);
  }
}

TEST(StereoPair, EyesStraddleTheCentreAndShareANearSphere) {
  View v;
  v.camera.eye = {0, -4, 0};
  const auto [left, right] = stereoPair(v, 0.2, 4.0, 2.5);
  EXPECT_NEAR(left.camera.eye.x, -0.1, 1e-12);
  EXPECT_NEAR(right.camera.eye.x, 0.1, 1e-12);
  EXPECT_EQ(left.camera.lookAt, right.camera.lookAt);
  EXPECT_EQ(left.sphereClip, right.sphereClip);
  EXPECT_EQ(left.sphereClip.centre, v.camera.eye);
  EXPECT_EQ(right.id, left.id + 1);
  EXPECT_EQ(left.name, "view-left");
}

}  // namespace
}  // namespace kiln
