// SPDX-License-Identifier: Apache-2.0
// Small value types for world-space geometry. Double precision: sample
// positions must be bit-identical in every brick that computes them.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace kiln {

struct Vec3 {
  double x = 0, y = 0, z = 0;

  constexpr double operator[](int axis) const { return axis == 0 ? x : axis == 1 ? y : z; }
  constexpr double& operator[](int axis) { return axis == 0 ? x : axis == 1 ? y : z; }
  friend constexpr bool operator==(const Vec3&, const Vec3&) = default;
};

constexpr Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
constexpr Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
constexpr Vec3 operator*(double s, Vec3 v) { return {s * v.x, s * v.y, s * v.z}; }
constexpr double dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
constexpr Vec3 cross(Vec3 a, Vec3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double length(Vec3 v) { return std::sqrt(dot(v, v)); }
inline Vec3 normalize(Vec3 v) { return (1.0 / length(v)) * v; }

// Axis-aligned box, half-open: a point p is inside when lo <= p < hi on every
// axis. Half-open boxes that share a face never both own a point on it.
struct Box3 {
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  Vec3 lo{-kInf, -kInf, -kInf};
  Vec3 hi{kInf, kInf, kInf};

  static constexpr Box3 everything() { return {}; }
  constexpr bool contains(Vec3 p) const {
    return lo.x <= p.x && p.x < hi.x && lo.y <= p.y && p.y < hi.y && lo.z <= p.z && p.z < hi.z;
  }
  constexpr bool empty() const { return !(lo.x < hi.x && lo.y < hi.y && lo.z < hi.z); }
  constexpr bool bounded() const {
    for (int a = 0; a < 3; ++a)
      if (!std::isfinite(lo[a]) || !std::isfinite(hi[a])) return false;
    return true;
  }
  constexpr Vec3 corner(int i) const {
    return {(i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z};
  }
  friend constexpr bool operator==(const Box3&, const Box3&) = default;
};

constexpr Box3 intersect(const Box3& a, const Box3& b) {
  return {{std::max(a.lo.x, b.lo.x), std::max(a.lo.y, b.lo.y), std::max(a.lo.z, b.lo.z)},
          {std::min(a.hi.x, b.hi.x), std::min(a.hi.y, b.hi.y), std::min(a.hi.z, b.hi.z)}};
}

// Distance from p to the closest point of the box (0 inside).
inline double distanceToBox(Vec3 p, const Box3& box) {
  double d2 = 0;
  for (int a = 0; a < 3; ++a) {
    double d = std::max({box.lo[a] - p[a], 0.0, p[a] - box.hi[a]});
    d2 += d * d;
  }
  return std::sqrt(d2);
}

std::string toString(Vec3 v);
std::string toString(const Box3& box);

// Pixel rectangle on the image, half-open [x0,x1) x [y0,y1), row 0 at the top.
struct PixelRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;

  // In 64 bits: a rectangle read from a damaged file may span more than int holds.
  constexpr int width() const { return x1 > x0 ? clampedSpan(x0, x1) : 0; }
  constexpr int height() const { return y1 > y0 ? clampedSpan(y0, y1) : 0; }
  constexpr bool empty() const { return width() == 0 || height() == 0; }
  constexpr long long area() const { return static_cast<long long>(width()) * height(); }
  static constexpr int clampedSpan(int lo, int hi) {
    const long long span = static_cast<long long>(hi) - lo;
    return span > 0x7fffffffLL ? 0x7fffffff : static_cast<int>(span);
  }
  constexpr bool overlaps(const PixelRect& o) const {
    return !empty() && !o.empty() && x0 < o.x1 && o.x0 < x1 && y0 < o.y1 && o.y0 < y1;
  }
  friend constexpr bool operator==(const PixelRect&, const PixelRect&) = default;
};

std::string toString(const PixelRect& rect);

}  // namespace kiln
