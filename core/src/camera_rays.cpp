// SPDX-License-Identifier: Apache-2.0
#include "kiln/core/camera_rays.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace kiln {

CameraRays::CameraRays(const View& view) : view_(view) {
  const Camera& c = view.camera;
  forward_ = normalize(c.lookAt - c.eye);
  right_ = normalize(cross(forward_, c.up));
  up_ = cross(right_, forward_);
  // From a centre: north axis, longitude 0 and longitude 90.
  north_ = normalize(c.up);
  east0_ = normalize(forward_ - dot(forward_, north_) * north_);
  east90_ = cross(north_, east0_);
  const double aspect = static_cast<double>(view.width) / view.height;
  halfHeight_ = c.projection == Projection::Perspective
                    ? std::tan(0.5 * c.verticalFovDegrees * std::numbers::pi / 180.0)
                    : 0.5 * c.orthoHeight;
  halfWidth_ = halfHeight_ * aspect;
}

Ray CameraRays::throughPixel(int x, int y) const {
  // Screen coordinates in [-1, 1], +sy up.
  const double sx = 2.0 * (x + 0.5) / view_.width - 1.0;
  const double sy = 1.0 - 2.0 * (y + 0.5) / view_.height;
  const Camera& c = view_.camera;
  constexpr double degree = std::numbers::pi / 180.0;
  const auto fromCentreRay = [&](double lon, double lat) {
    return Ray{c.eye, normalize((std::cos(lat) * std::cos(lon)) * east0_ + (std::cos(lat) * std::sin(lon)) * east90_ +
                                std::sin(lat) * north_)};
  };
  switch (c.projection) {
    case Projection::LonLat: return fromCentreRay(180.0 * sx * degree, 45.0 * sy * degree);
    case Projection::Sphere: return fromCentreRay(180.0 * sx * degree, 90.0 * sy * degree);
    case Projection::NorthPole:
      return fromCentreRay(std::atan2(sy, sx), (90.0 - 45.0 * std::hypot(sx, sy)) * degree);
    case Projection::SouthPole:
      return fromCentreRay(std::atan2(-sy, sx), -(90.0 - 45.0 * std::hypot(sx, sy)) * degree);
    default: break;
  }
  if (c.projection == Projection::Perspective)
    return {c.eye, normalize(forward_ + (sx * halfWidth_) * right_ + (sy * halfHeight_) * up_)};
  return {c.eye + (sx * halfWidth_) * right_ + (sy * halfHeight_) * up_, forward_};
}

void CameraRays::throughRow(int x0, int y, int count, Ray* out) const {
  const Camera& c = view_.camera;
  if (fromCentre(c.projection)) {
    for (int i = 0; i < count; ++i) out[i] = throughPixel(x0 + i, y);
    return;
  }
  // throughPixel's expressions, in its order: the same rounding.
  const double sy = 1.0 - 2.0 * (y + 0.5) / view_.height;
  const Vec3 alongY = (sy * halfHeight_) * up_;
  const bool perspective = c.projection == Projection::Perspective;
  for (int i = 0; i < count; ++i) {
    const double sx = 2.0 * (x0 + i + 0.5) / view_.width - 1.0;
    const Vec3 alongX = (sx * halfWidth_) * right_;
    out[i] = perspective ? Ray{c.eye, normalize(forward_ + alongX + alongY)} : Ray{c.eye + alongX + alongY, forward_};
  }
}

bool CameraRays::pixelOfDirection(Vec3 direction, double& px, double& py) const {
  const Projection projection = view_.camera.projection;
  if (!fromCentre(projection)) return false;
  const Vec3 d = normalize(direction);
  const double lon = std::atan2(dot(d, east90_), dot(d, east0_));
  const double latDegrees = std::asin(std::clamp(dot(d, north_), -1.0, 1.0)) * 180.0 / std::numbers::pi;
  double sx = 0, sy = 0;
  switch (projection) {
    case Projection::LonLat:
      sx = lon / std::numbers::pi, sy = latDegrees / 45.0;
      if (std::abs(sy) > 1) return false;
      break;
    case Projection::Sphere: sx = lon / std::numbers::pi, sy = latDegrees / 90.0; break;
    case Projection::NorthPole: {
      const double r = (90.0 - latDegrees) / 45.0;
      sx = r * std::cos(lon), sy = r * std::sin(lon);
      break;
    }
    default: {  // south pole: the mirror image, as throughPixel casts it
      const double r = (90.0 + latDegrees) / 45.0;
      sx = r * std::cos(lon), sy = -r * std::sin(lon);
      break;
    }
  }
  if (std::abs(sx) > 1 || std::abs(sy) > 1) return false;
  px = 0.5 * (sx + 1.0) * view_.width;
  py = 0.5 * (1.0 - sy) * view_.height;
  return true;
}

bool CameraRays::project(Vec3 p, double& px, double& py) const {
  const Vec3 d = p - view_.camera.eye;
  double sx, sy;
  if (view_.camera.projection == Projection::Perspective) {
    const double depth = dot(d, forward_);
    if (depth <= 1e-9) return false;
    sx = dot(d, right_) / (depth * halfWidth_);
    sy = dot(d, up_) / (depth * halfHeight_);
  } else {
    sx = dot(d, right_) / halfWidth_;
    sy = dot(d, up_) / halfHeight_;
  }
  px = 0.5 * (sx + 1.0) * view_.width;
  py = 0.5 * (1.0 - sy) * view_.height;
  return std::isfinite(px) && std::isfinite(py);
}

PixelRect CameraRays::screenRect(const Box3& box) const {
  const PixelRect whole{0, 0, view_.width, view_.height};
  if (box.empty()) return {};
  // Views from a centre wrap around (dateline, poles): whole image, which
  // transparent-tile skipping keeps cheap in dumps.
  if (!box.bounded() || fromCentre(view_.camera.projection)) return whole;
  double xMin = 1e300, xMax = -1e300, yMin = 1e300, yMax = -1e300;
  for (int i = 0; i < 8; ++i) {
    double px, py;
    if (!project(box.corner(i), px, py)) return whole;  // the box reaches behind the eye
    xMin = std::min(xMin, px), xMax = std::max(xMax, px);
    yMin = std::min(yMin, py), yMax = std::max(yMax, py);
  }
  // One pixel of margin absorbs rounding between projection and ray casting.
  const auto clampX = [&](double v) { return static_cast<int>(std::clamp(v, 0.0, static_cast<double>(view_.width))); };
  const auto clampY = [&](double v) { return static_cast<int>(std::clamp(v, 0.0, static_cast<double>(view_.height))); };
  PixelRect rect{clampX(std::floor(xMin) - 1), clampY(std::floor(yMin) - 1), clampX(std::ceil(xMax) + 1),
                 clampY(std::ceil(yMax) + 1)};
  return rect.empty() ? PixelRect{} : rect;
}

bool intersect(const Ray& ray, const Box3& box, double& tEnter, double& tExit) {
  tEnter = -Box3::kInf;
  tExit = Box3::kInf;
  for (int a = 0; a < 3; ++a) {
    const double o = ray.origin[a], d = ray.direction[a];
    if (d == 0) {
      if (o < box.lo[a] || o > box.hi[a]) return false;
      continue;
    }
    double t0 = (box.lo[a] - o) / d, t1 = (box.hi[a] - o) / d;
    if (t0 > t1) std::swap(t0, t1);
    tEnter = std::max(tEnter, t0);
    tExit = std::min(tExit, t1);
  }
  return tEnter <= tExit;
}

}  // namespace kiln
