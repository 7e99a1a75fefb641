// SPDX-License-Identifier: Apache-2.0
#include "kiln/render/sample_lattice.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace kiln::render {

namespace {

// The first k with k * step >= t, k * step computed as every brick computes
// it. The guess only starts the search (the loops make it exact). Bounds
// 2^62 steps or more away (a sphere of radius 1e17, a far plane of a nearly
// parallel half-space) saturate: no sample of any brick lies that far, the
// index past which an infinite far bound has none is 2^62 - 1, and the
// search would otherwise run for ever.
std::int64_t firstAtOrAfter(double t, double step) {
  constexpr double kFarthest = 4611686018427387904.0;  // 2^62
  const double guess = std::max(t, -1e300) / step;
  if (!(guess < kFarthest)) return std::int64_t{1} << 62;
  if (!(guess > -kFarthest)) return -(std::int64_t{1} << 62);
  auto k = static_cast<std::int64_t>(std::ceil(guess));
  while (static_cast<double>(k) * step < t) ++k;
  while (static_cast<double>(k - 1) * step >= t) --k;
  return k;
}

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

constexpr std::int64_t kUnsolved = std::numeric_limits<std::int64_t>::min();

// A clip parameter and the first lattice index at or after it, solved when a
// layer first needs it: a radius two layers share, or the near plane, is
// solved once per ray (or once per view, see LayeredSampleRuns).
struct Bound {
  double t = 0;
  mutable std::int64_t k = kUnsolved;
  std::int64_t first(double step) const {
    if (k == kUnsolved) k = firstAtOrAfter(t, step);
    return k;
  }
};

// Where the ray is within radius r of the centre: [enter, exit).
struct Ball {
  bool hit = false;
  Bound enter, exit;
};

Ball ballOf(const RayClip& c, double r) {
  const double disc = c.b * c.b - (c.c0 - r * r);
  if (!(disc > 0)) return {};
  const double root = std::sqrt(disc);
  return {true, {-c.b - root}, {-c.b + root}};
}

double innerRadius(const View& view, std::uint32_t layer) {
  return view.shellRadii.size() >= 2 ? std::max(view.sphereClip.innerRadius, view.shellRadii[layer])
                                     : view.sphereClip.innerRadius;
}
double outerRadius(const View& view, std::uint32_t layer) {
  return view.shellRadii.size() >= 2 ? std::min(view.sphereClip.outerRadius, view.shellRadii[layer + 1])
                                     : view.sphereClip.outerRadius;
}
bool innerNeeded(double inner) { return inner > 0; }
bool outerNeeded(double outer) { return outer < Box3::kInf; }

// A parameter interval [from, to) whose ends are bounds held elsewhere.
struct Piece {
  const Bound* from;
  const Bound* to;
};

// The intervals between two spheres (balls given by the caller, so a radius
// two layers share is solved once). Comparisons are those of std::max and
// std::min, so the ends are bit for bit what they pick.
int clipShell(const RayClip& c, const Bound& near, const Bound& far, double inner, const Ball& innerBall, double outer,
              const Ball& outerBall, Piece (&pieces)[2]) {
  if (c.none) return 0;
  const Bound* lo = &near;
  const Bound* hi = &far;
  if (outerNeeded(outer)) {
    if (!outerBall.hit) return 0;
    if (lo->t < outerBall.enter.t) lo = &outerBall.enter;
    if (outerBall.exit.t < hi->t) hi = &outerBall.exit;
  }
  if (!(lo->t < hi->t)) return 0;
  if (innerNeeded(inner) && innerBall.hit && innerBall.enter.t < hi->t && innerBall.exit.t > lo->t) {
    int n = 0;
    if (lo->t < innerBall.enter.t) pieces[n++] = {lo, &innerBall.enter};
    if (innerBall.exit.t < hi->t) pieces[n++] = {&innerBall.exit, hi};
    return n;
  }
  pieces[0] = {lo, hi};
  return 1;
}

Ball ballIfNeeded(const RayClip& c, double r, bool needed) { return needed ? ballOf(c, r) : Ball{}; }

// First and last k with from <= k * step < to (false when there is none);
// an infinite `to` ends at 2^62 - 1.
bool latticeRangeOf(const Piece& piece, double step, std::int64_t& kA, std::int64_t& kB) {
  if (!(piece.to->t > piece.from->t)) return false;
  kA = piece.from->first(step);
  if (piece.to->t >= Box3::kInf) {
    kB = std::numeric_limits<std::int64_t>::max() / 2;
    return true;
  }
  kB = piece.to->first(step) - 1;  // the last k with k * step < to
  return kA <= kB;
}

// Written in place: a SampleRuns returned and then copied whole is read
// before its separate stores can be forwarded, a stall as long as the rest.
void runsOf(int count, const Piece (&pieces)[2], double step, OwnedRange owned, SampleRuns& runs) {
  runs.count = 0;
  for (int piece = 0; piece < count; ++piece) {
    std::int64_t kA, kB;
    if (!latticeRangeOf(pieces[piece], step, kA, kB)) continue;
    kA = std::max(kA, owned.first), kB = std::min(kB, owned.last);
    if (kA > kB) continue;
    runs.first[runs.count] = kA, runs.last[runs.count] = kB;
    ++runs.count;
  }
}

// One layer's pieces for a ray, with its balls solved here.
int layerPieces(const RayClip& c, const Bound& near, const Bound& far, const View& view, std::uint32_t layer,
                Ball (&balls)[2], Piece (&pieces)[2]) {
  const double inner = innerRadius(view, layer), outer = outerRadius(view, layer);
  balls[0] = ballIfNeeded(c, inner, innerNeeded(inner)), balls[1] = ballIfNeeded(c, outer, outerNeeded(outer));
  return clipShell(c, near, far, inner, balls[0], outer, balls[1], pieces);
}

// A layer clipped by near and far alone (no half-space, no sphere: most
// views): its one piece, and so its lattice indices, are the same for
// every ray, exactly what clipShell and runsOf give.
struct NearFarRun {
  bool only = false;  // the layer is clipped by near and far alone
  std::int64_t kA = 0, kB = -1;  // kA > kB: no sample between them
  SampleRuns within(OwnedRange owned) const {
    SampleRuns runs;
    const std::int64_t a = std::max(kA, owned.first), b = std::min(kB, owned.last);
    if (a <= b) runs.count = 1, runs.first[0] = a, runs.last[0] = b;
    return runs;
  }
};

NearFarRun nearFarRun(const View& view, std::uint32_t layer) {
  NearFarRun run;
  run.only = view.halfSpaces.empty() && !innerNeeded(innerRadius(view, layer)) && !outerNeeded(outerRadius(view, layer));
  if (!run.only || !(view.nearDistance < view.farDistance)) return run;
  run.kA = firstAtOrAfter(view.nearDistance, view.step);
  run.kB = view.farDistance >= Box3::kInf ? std::numeric_limits<std::int64_t>::max() / 2
                                          : firstAtOrAfter(view.farDistance, view.step) - 1;
  return run;
}

}  // namespace

namespace {

// The runs of one layer for a ray from the centre, in lattice indices: the
// samples of an intersection of intervals are the intersection of their
// samples (k * step is monotone in k), so the maxima and minima of the
// bounds' first indices give exactly what clipShell and runsOf give.
void centredLayerRuns(std::int64_t from, std::int64_t to, bool innerNeeded, bool outerNeeded,
                      const LayeredSampleRuns::Sphere& inner, const LayeredSampleRuns::Sphere& outer,
                      std::int64_t ownedFirst, std::int64_t ownedLast, SampleRuns& runs) {
  runs.count = 0;
  if (outerNeeded) {
    if (!outer.hit) return;
    from = std::max(from, outer.kEnter), to = std::min(to, outer.kExit);
  }
  // [from, to) less the inner ball [kEnter, kExit): at most two pieces.
  std::int64_t a[2] = {from, from}, b[2] = {to, to};
  int pieces = 1;
  if (innerNeeded && inner.hit) b[0] = std::min(to, inner.kEnter), a[1] = std::max(from, inner.kExit), pieces = 2;
  for (int i = 0; i < pieces; ++i) {
    const std::int64_t kA = std::max(a[i], ownedFirst), kB = std::min(b[i] - 1, ownedLast);
    if (kA > kB) continue;
    runs.first[runs.count] = kA, runs.last[runs.count] = kB;
    ++runs.count;
  }
}

}  // namespace

LayeredSampleRuns::LayeredSampleRuns(const View& view) : view_(&view) {
  // A ray that starts at the centre has b = 0 and c0 = 0 (b may be -0, which
  // gives the same roots): its balls are these whatever its direction.
  RayClip fromCentre;
  for (std::uint32_t layer = 0; layer < layerCount(view); ++layer) {
    const double inner = innerRadius(view, layer), outer = outerRadius(view, layer);
    Ball balls[2] = {ballIfNeeded(fromCentre, inner, innerNeeded(inner)),
                     ballIfNeeded(fromCentre, outer, outerNeeded(outer))};
    Sphere spheres[2];
    for (int i = 0; i < 2; ++i)
      if (balls[i].hit)
        spheres[i] = {true, balls[i].enter.t, balls[i].exit.t, balls[i].enter.first(view.step), balls[i].exit.first(view.step)};
    const NearFarRun run = nearFarRun(view, layer);
    layers_.push_back({inner, outer, spheres[0], spheres[1], run.only, run.kA, run.kB});
  }
  // As operator() below solves them for a ray from the centre, uncut (the
  // cut to the brick is a max and a min, so it may come last).
  if (!view.halfSpaces.empty()) return;
  const Bound near{view.nearDistance}, far{view.farDistance};
  const std::int64_t from = near.first(view.step);
  const std::int64_t to = view.farDistance >= Box3::kInf ? std::numeric_limits<std::int64_t>::max() / 2 + 1
                                                         : far.first(view.step);
  for (const Layer& l : layers_) {
    SampleRuns& runs = centredRuns_.emplace_back();
    if (view.nearDistance < view.farDistance)
      centredLayerRuns(from, to, innerNeeded(l.inner), outerNeeded(l.outer), l.innerFromCentre, l.outerFromCentre,
                       std::numeric_limits<std::int64_t>::min(), std::numeric_limits<std::int64_t>::max(), runs);
  }
}

void LayeredSampleRuns::operator()(const Ray& ray, const OwnedRange& owned, std::span<SampleRuns> runs) const {
  const View& view = *view_;
  if (!centredRuns_.empty() && !owned.empty() && ray.origin == view.sphereClip.centre) {
    // The view's runs cut to the brick (a fifth of the shells' own cost, solved per ray).
    for (std::uint32_t layer = 0; layer < runs.size(); ++layer) {
      const SampleRuns& whole = centredRuns_[layer];
      SampleRuns& cut = runs[layer];
      cut.count = 0;
      for (int i = 0; i < whole.count; ++i) {
        const std::int64_t kA = std::max(whole.first[i], owned.first), kB = std::min(whole.last[i], owned.last);
        if (kA > kB) continue;
        cut.first[cut.count] = kA, cut.last[cut.count] = kB;
        ++cut.count;
      }
    }
    return;
  }
  const RayClip c = clipRay(ray, view);
  if (owned.empty() || c.none) {
    for (SampleRuns& r : runs) r = {};
    return;
  }
  const Bound near{c.lo}, far{c.hi};
  if (ray.origin == view.sphereClip.centre) {
    if (!(c.lo < c.hi)) {  // nothing between near and far: clipShell's first test
      for (SampleRuns& r : runs) r = {};
      return;
    }
    // Samples at or after the near bound, and before the far one (none past
    // the largest index a run may end at when the far bound is infinite).
    const std::int64_t from = near.first(view.step);
    const std::int64_t to = c.hi >= Box3::kInf ? std::numeric_limits<std::int64_t>::max() / 2 + 1 : far.first(view.step);
    const std::int64_t ownedFirst = owned.first, ownedLast = owned.last;
    for (std::uint32_t layer = 0; layer < runs.size(); ++layer) {
      const Layer& l = layers_[layer];
      centredLayerRuns(from, to, innerNeeded(l.inner), outerNeeded(l.outer), l.innerFromCentre, l.outerFromCentre,
                       ownedFirst, ownedLast, runs[layer]);
    }
    return;
  }
  // Otherwise each layer's outer sphere is the next one's inner: the last
  // two balls are kept, each with its lattice indices once solved.
  Ball balls[2];
  double radii[2] = {-1, -1};
  int nextSlot = 0;
  const Ball none;
  const auto ball = [&](double r, bool needed) -> const Ball& {
    if (!needed) return none;
    for (int i = 0; i < 2; ++i)
      if (radii[i] == r) {
        nextSlot = i ^ 1;  // the one found is kept for the other end of the layer
        return balls[i];
      }
    const int slot = nextSlot;
    balls[slot] = ballOf(c, r), radii[slot] = r, nextSlot ^= 1;
    return balls[slot];
  };
  for (std::uint32_t layer = 0; layer < runs.size(); ++layer) {
    const Layer& l = layers_[layer];
    const Ball& innerBall = ball(l.inner, innerNeeded(l.inner));
    const Ball& outerBall = ball(l.outer, outerNeeded(l.outer));
    Piece pieces[2];
    runsOf(clipShell(c, near, far, l.inner, innerBall, l.outer, outerBall, pieces), pieces, view.step, owned, runs[layer]);
  }
}

OwnedRange ownedRange(const Ray& ray, const Box3& owned, double step) {
  OwnedRange range;
  double tEnter, tExit;
  if (!intersect(ray, owned, tEnter, tExit)) return range;
  // The exact half-open test on the bit-identical position, at both ends of
  // the range (a straight ray meets a box in one contiguous run of k).
  const auto owns = [&](std::int64_t k) { return owned.contains(ray.origin + (static_cast<double>(k) * step) * ray.direction); };
  // Rounded inline (libm's ceil and floor are calls on baseline x86-64);
  // the guesses only start the exact search below.
  const double first = tEnter / step, last = tExit / step;
  auto kFirst = static_cast<std::int64_t>(first), kLast = static_cast<std::int64_t>(last);
  kFirst += static_cast<double>(kFirst) < first ? 0 : -1;  // ceil - 1
  kLast += static_cast<double>(kLast) > last ? 0 : 1;      // floor + 1
  while (kFirst <= kLast && !owns(kFirst)) ++kFirst;
  while (kLast >= kFirst && !owns(kLast)) --kLast;
  range.first = kFirst, range.last = kLast;
  return range;
}

SampleRuns layerSampleRuns(const Ray& ray, const View& view, std::uint32_t layer, OwnedRange owned) {
  if (owned.empty()) return {};
  if (const NearFarRun run = nearFarRun(view, layer); run.only) return run.within(owned);
  const RayClip c = clipRay(ray, view);
  const Bound near{c.lo}, far{c.hi};
  Ball balls[2];
  Piece pieces[2];
  SampleRuns runs;
  runsOf(layerPieces(c, near, far, view, layer, balls, pieces), pieces, view.step, owned, runs);
  return runs;
}

SampleRuns LayeredSampleRuns::operator()(const Ray& ray, const OwnedRange& owned, std::uint32_t layer) const {
  const Layer& l = layers_[layer];
  if (owned.empty()) return {};
  if (l.nearFarOnly) return NearFarRun{true, l.nearFarFirst, l.nearFarLast}.within(owned);
  return layerSampleRuns(ray, *view_, layer, owned);
}

}  // namespace kiln::render
