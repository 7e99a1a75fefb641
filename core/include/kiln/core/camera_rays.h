// SPDX-License-Identifier: Apache-2.0
// Rays of a view's camera, the screen footprint of a world box, and the pixel
// a direction from a centre lands on. In core: the renderer casts these rays,
// and the finish job orders and resamples with them.
#pragma once

#include "kiln/core/geometry.h"
#include "kiln/core/view.h"

namespace kiln {

struct Ray {
  Vec3 origin;
  Vec3 direction;  // unit length: the parameter t is a world distance
};

class CameraRays {
 public:
  explicit CameraRays(const View& view);

  // The ray through the centre of pixel (x, y), row 0 at the top. Every brick
  // gets bit-identical rays, so all bricks share one sample lattice.
  Ray throughPixel(int x, int y) const;
  // out[i] = throughPixel(x0 + i, y), bit for bit, for i < count: a row's
  // share of the work done once and the rays' chains side by side (a
  // packet's lanes).
  void throughRow(int x0, int y, int count, Ray* out) const;

  // Pixels whose rays may meet the box: a conservative rectangle, clamped to
  // the image. The whole image when the box reaches behind a perspective eye.
  PixelRect screenRect(const Box3& box) const;

  // Views from a centre: where the ray of `direction` crosses the image, in
  // continuous pixel coordinates (pixel (x, y) spans [x, x+1) x [y, y+1)),
  // the inverse of throughPixel. False when the image does not see it.
  bool pixelOfDirection(Vec3 direction, double& px, double& py) const;

  // The frame of views from a centre: longitude 0 and 90 on the equator.
  Vec3 east0() const { return east0_; }
  Vec3 east90() const { return east90_; }

 private:
  // Screen coordinates (pixels) of a point in front of the camera.
  bool project(Vec3 p, double& px, double& py) const;

  const View& view_;
  Vec3 forward_, right_, up_;
  Vec3 north_, east0_, east90_;  // views from a centre
  double halfHeight_;  // perspective: tan(fov/2); orthographic: half the world height
  double halfWidth_;
};

// The parameter interval [tEnter, tExit] where the ray is inside the closed
// box; false when it misses.
bool intersect(const Ray& ray, const Box3& box, double& tEnter, double& tExit);

}  // namespace kiln
