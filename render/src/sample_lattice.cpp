// SPDX-License-Identifier: Apache-2.0
#include "kiln/render/sample_lattice.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace kiln::render {

int clipIntervals(const Ray& ray, const View& view, std::uint32_t layer, double (&t0)[2], double (&t1)[2]) {
  double lo = view.nearDistance, hi = view.farDistance;
  for (const HalfSpace& h : view.halfSpaces) {
    const double dn = dot(h.normal, ray.direction), at = dot(h.normal, h.point - ray.origin);
    if (dn > 0) lo = std::max(lo, at / dn);
    else if (dn < 0) hi = std::min(hi, at / dn);
    else if (at > 0) return 0;  // parallel and outside
  }
  double inner = view.sphereClip.innerRadius, outer = view.sphereClip.outerRadius;
  if (view.shellRadii.size() >= 2) {
    inner = std::max(inner, view.shellRadii[layer]);
    outer = std::min(outer, view.shellRadii[layer + 1]);
  }
  // Where the ray is within radius r of the centre: [tA, tB).
  const Vec3 oc = ray.origin - view.sphereClip.centre;
  const double b = dot(ray.direction, oc), c0 = dot(oc, oc);
  const auto ball = [&](double r, double& tA, double& tB) {
    const double disc = b * b - (c0 - r * r);
    if (!(disc > 0)) return false;
    const double root = std::sqrt(disc);
    tA = -b - root, tB = -b + root;
    return true;
  };
  if (outer < Box3::kInf) {
    double tA, tB;
    if (!ball(outer, tA, tB)) return 0;
    lo = std::max(lo, tA), hi = std::min(hi, tB);
  }
  if (!(lo < hi)) return 0;
  double tC, tD;
  if (inner > 0 && ball(inner, tC, tD) && tC < hi && tD > lo) {
    int n = 0;
    if (lo < tC) t0[n] = lo, t1[n] = tC, ++n;
    if (tD < hi) t0[n] = tD, t1[n] = hi, ++n;
    return n;
  }
  t0[0] = lo, t1[0] = hi;
  return 1;
}

bool latticeRange(double lo, double hi, double step, std::int64_t& kA, std::int64_t& kB) {
  if (!(hi > lo)) return false;
  kA = static_cast<std::int64_t>(std::ceil(std::max(lo, -1e300) / step));
  while (static_cast<double>(kA) * step < lo) ++kA;
  while (static_cast<double>(kA - 1) * step >= lo) --kA;
  if (hi >= Box3::kInf) {
    kB = std::numeric_limits<std::int64_t>::max() / 2;
    return true;
  }
  kB = static_cast<std::int64_t>(std::ceil(hi / step));
  while (static_cast<double>(kB) * step >= hi) --kB;
  while (static_cast<double>(kB + 1) * step < hi) ++kB;
  return kA <= kB;
}

OwnedRange ownedRange(const Ray& ray, const Box3& owned, double step) {
  OwnedRange range;
  double tEnter, tExit;
  if (!intersect(ray, owned, tEnter, tExit)) return range;
  // The exact half-open test on the bit-identical position, at both ends of
  // the range (a straight ray meets a box in one contiguous run of k).
  const auto owns = [&](std::int64_t k) { return owned.contains(ray.origin + (static_cast<double>(k) * step) * ray.direction); };
  auto kFirst = static_cast<std::int64_t>(std::ceil(tEnter / step)) - 1;
  auto kLast = static_cast<std::int64_t>(std::floor(tExit / step)) + 1;
  while (kFirst <= kLast && !owns(kFirst)) ++kFirst;
  while (kLast >= kFirst && !owns(kLast)) --kLast;
  range.first = kFirst, range.last = kLast;
  return range;
}

SampleRuns ownedSampleRuns(const Ray& ray, const Box3& owned, const View& view, std::uint32_t layer) {
  return layerSampleRuns(ray, view, layer, ownedRange(ray, owned, view.step));
}

SampleRuns layerSampleRuns(const Ray& ray, const View& view, std::uint32_t layer, OwnedRange owned) {
  SampleRuns runs;
  if (owned.empty()) return runs;
  const std::int64_t kFirst = owned.first, kLast = owned.last;
  double c0[2], c1[2];
  const int pieces = clipIntervals(ray, view, layer, c0, c1);
  for (int piece = 0; piece < pieces; ++piece) {
    std::int64_t kA, kB;
    if (!latticeRange(c0[piece], c1[piece], view.step, kA, kB)) continue;
    kA = std::max(kA, kFirst), kB = std::min(kB, kLast);
    if (kA > kB) continue;
    runs.first[runs.count] = kA, runs.last[runs.count] = kB;
    ++runs.count;
  }
  return runs;
}

}  // namespace kiln::render
