// SPDX-License-Identifier: Apache-2.0
#include "kiln/render/sample_lattice.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace kiln::render {

namespace {

// The first k with k * step >= t, k * step computed as every brick computes
// it. The guess only starts the search (the loops make it exact), so it may
// come from a multiplication by 1 / step instead of a division.
std::int64_t firstAtOrAfter(double t, double step, double guess) {
  auto k = static_cast<std::int64_t>(std::ceil(guess));
  while (static_cast<double>(k) * step < t) ++k;
  while (static_cast<double>(k - 1) * step >= t) --k;
  return k;
}
std::int64_t firstAtOrAfter(double t, double step) { return firstAtOrAfter(t, step, std::max(t, -1e300) / step); }

// The ray's clip by near/far and the half-spaces, and what every sphere
// test of it shares.
struct RayClip {
  bool none = false;  // parallel to a half-space and outside it
  double lo = 0, hi = 0;
  double b = 0, c0 = 0;  // ray . (origin - centre), |origin - centre|^2
};

RayClip clipRay(const Ray& ray, const View& view) {
  RayClip c;
  c.lo = view.nearDistance, c.hi = view.farDistance;
  for (const HalfSpace& h : view.halfSpaces) {
    const double dn = dot(h.normal, ray.direction), at = dot(h.normal, h.point - ray.origin);
    if (dn > 0) c.lo = std::max(c.lo, at / dn);
    else if (dn < 0) c.hi = std::min(c.hi, at / dn);
    else if (at > 0) c.none = true;  // parallel and outside
  }
  const Vec3 oc = ray.origin - view.sphereClip.centre;
  c.b = dot(ray.direction, oc), c.c0 = dot(oc, oc);
  return c;
}

// Where the ray is within radius r of the centre: [tA, tB).
struct Ball {
  bool hit = false;
  double tA = 0, tB = 0;
};

Ball ballOf(const RayClip& c, double r) {
  const double disc = c.b * c.b - (c.c0 - r * r);
  if (!(disc > 0)) return {};
  const double root = std::sqrt(disc);
  return {true, -c.b - root, -c.b + root};
}

double innerRadius(const View& view, std::uint32_t layer) {
  return view.shellRadii.size() >= 2 ? std::max(view.sphereClip.innerRadius, view.shellRadii[layer])
                                     : view.sphereClip.innerRadius;
}
double outerRadius(const View& view, std::uint32_t layer) {
  return view.shellRadii.size() >= 2 ? std::min(view.sphereClip.outerRadius, view.shellRadii[layer + 1])
                                     : view.sphereClip.outerRadius;
}

// The intervals between two spheres (balls computed by the caller, so a
// radius two layers share is solved once).
int clipShell(const RayClip& c, double inner, const Ball& innerBall, double outer, const Ball& outerBall, double (&t0)[2],
              double (&t1)[2]) {
  if (c.none) return 0;
  double lo = c.lo, hi = c.hi;
  if (outer < Box3::kInf) {
    if (!outerBall.hit) return 0;
    lo = std::max(lo, outerBall.tA), hi = std::min(hi, outerBall.tB);
  }
  if (!(lo < hi)) return 0;
  if (inner > 0 && innerBall.hit && innerBall.tA < hi && innerBall.tB > lo) {
    int n = 0;
    if (lo < innerBall.tA) t0[n] = lo, t1[n] = innerBall.tA, ++n;
    if (innerBall.tB < hi) t0[n] = innerBall.tB, t1[n] = hi, ++n;
    return n;
  }
  t0[0] = lo, t1[0] = hi;
  return 1;
}

Ball ballIfNeeded(const RayClip& c, double r, bool needed) { return needed ? ballOf(c, r) : Ball{}; }

// firstAtOrAfter, remembering the last boundary solved: one layer's far end
// is the next one's near end.
struct LatticeCache {
  double step, inverse = 1.0 / step;
  double t = std::numeric_limits<double>::quiet_NaN();
  std::int64_t k = 0;
  std::int64_t first(double at) {
    if (!(at == t)) t = at, k = firstAtOrAfter(at, step, std::max(at, -1e300) * inverse);
    return k;
  }
};

// latticeRange with the first-k function given (solved, or remembered).
template <class FirstAtOrAfter>
bool latticeRangeWith(FirstAtOrAfter first, double lo, double hi, std::int64_t& kA, std::int64_t& kB) {
  if (!(hi > lo)) return false;
  kA = first(lo);
  if (hi >= Box3::kInf) {
    kB = std::numeric_limits<std::int64_t>::max() / 2;
    return true;
  }
  kB = first(hi) - 1;  // the last k with k * step < hi
  return kA <= kB;
}

SampleRuns runsOf(int pieces, const double (&c0)[2], const double (&c1)[2], double step, OwnedRange owned,
                  LatticeCache* cache = nullptr) {
  SampleRuns runs;
  for (int piece = 0; piece < pieces; ++piece) {
    std::int64_t kA, kB;
    const bool any = cache ? latticeRangeWith([&](double t) { return cache->first(t); }, c0[piece], c1[piece], kA, kB)
                           : latticeRange(c0[piece], c1[piece], step, kA, kB);
    if (!any) continue;
    kA = std::max(kA, owned.first), kB = std::min(kB, owned.last);
    if (kA > kB) continue;
    runs.first[runs.count] = kA, runs.last[runs.count] = kB;
    ++runs.count;
  }
  return runs;
}

}  // namespace

int clipIntervals(const Ray& ray, const View& view, std::uint32_t layer, double (&t0)[2], double (&t1)[2]) {
  const RayClip c = clipRay(ray, view);
  const double inner = innerRadius(view, layer), outer = outerRadius(view, layer);
  return clipShell(c, inner, ballIfNeeded(c, inner, inner > 0), outer, ballIfNeeded(c, outer, outer < Box3::kInf), t0, t1);
}

void layeredSampleRuns(const Ray& ray, const View& view, OwnedRange owned, std::span<SampleRuns> runs) {
  for (SampleRuns& r : runs) r = {};
  if (owned.empty()) return;
  const RayClip c = clipRay(ray, view);
  // Each layer's outer sphere is the next one's inner: solved once.
  double previousRadius = -1;
  Ball previous;
  LatticeCache lattice{view.step};
  const auto ball = [&](double r, bool needed) {
    if (!needed) return Ball{};
    if (r != previousRadius) previous = ballOf(c, r), previousRadius = r;
    return previous;
  };
  for (std::uint32_t layer = 0; layer < runs.size(); ++layer) {
    const double inner = innerRadius(view, layer), outer = outerRadius(view, layer);
    const Ball innerBall = ball(inner, inner > 0), outerBall = ball(outer, outer < Box3::kInf);
    double c0[2], c1[2];
    runs[layer] = runsOf(clipShell(c, inner, innerBall, outer, outerBall, c0, c1), c0, c1, view.step, owned, &lattice);
  }
}

bool latticeRange(double lo, double hi, double step, std::int64_t& kA, std::int64_t& kB) {
  return latticeRangeWith([step](double t) { return firstAtOrAfter(t, step); }, lo, hi, kA, kB);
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

SampleRuns layerSampleRuns(const Ray& ray, const View& view, std::uint32_t layer, OwnedRange owned) {
  if (owned.empty()) return {};
  double c0[2], c1[2];
  const int pieces = clipIntervals(ray, view, layer, c0, c1);
  return runsOf(pieces, c0, c1, view.step, owned);
}

}  // namespace kiln::render
