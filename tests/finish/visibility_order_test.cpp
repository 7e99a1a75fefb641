// SPDX-License-Identifier: Apache-2.0
// Visibility order checked against brute force: walking rays from the eye
// through a decomposition must meet the bricks in an order consistent with
// visibilityOrder(), for eyes outside, on a face, on a corner and inside.
#include "kiln_test.h"

#include <functional>
#include <numeric>
#include <random>

#include "kiln/core/error.h"
#include "kiln/finish/composite.h"
#include "kiln/finish/visibility_order.h"
#include "kiln/scenes/decomposition.h"
#include "kiln/core/camera_rays.h"

namespace kiln::finish {
namespace {

std::vector<Box3> unevenGridBoxes() {
  const scenes::AxisCuts cuts{{{0, 3, 4, 10}, {0, 6, 10}, {0, 1, 5, 7, 10}}};
  std::vector<Box3> boxes;
  for (const scenes::BrickExtent& e : scenes::decompose(cuts)) {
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
  const CameraRays rays(view);
  std::vector<PixelRect> rects;
  for (const Box3& b : boxes) rects.push_back(rays.screenRect(b));
  const std::vector<std::size_t> order = visibilityOrder(view, boxes, rects);
  ASSERT_EQ(order.size(), boxes.size());
  std::vector<std::size_t> rank(boxes.size());
  for (std::size_t i = 0; i < order.size(); ++i) rank[order[i]] = i;

  for (int y = 0; y < view.height; y += 3)
    for (int x = 0; x < view.width; x += 3) {
      const Ray ray = rays.throughPixel(x, y);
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

}  // namespace
}  // namespace kiln::finish

namespace kiln::finish {
namespace {

// Random decompositions: a k-d tree over [-1,1]^3 cut on a 1/8 lattice, some
// leaves dropped (a solver skipping empty space), some refined 2x2x2 (AMR).
std::vector<Box3> randomDecomposition(std::mt19937& rng) {
  std::vector<Box3> leaves;
  std::uniform_int_distribution<int> coin(0, 99);
  const std::function<void(Box3, int)> split = [&](Box3 b, int depth) {
    const int axis = coin(rng) % 3;
    const double lo = b.lo[axis], hi = b.hi[axis];
    const int slots = static_cast<int>(std::lround((hi - lo) * 8));
    if (depth == 0 || slots < 2 || coin(rng) < 15) {
      leaves.push_back(b);
      return;
    }
    const double at = lo + (1 + coin(rng) % (slots - 1)) / 8.0;
    Box3 a = b, c = b;
    a.hi[axis] = at, c.lo[axis] = at;
    split(a, depth - 1), split(c, depth - 1);
  };
  split(Box3{{-1, -1, -1}, {1, 1, 1}}, 6);
  std::vector<Box3> boxes;
  for (const Box3& b : leaves) {
    const int roll = coin(rng);
    if (roll < 15) continue;  // missing brick
    if (roll < 30) {          // refined into eight
      const Vec3 mid = 0.5 * (b.lo + b.hi);
      for (int i = 0; i < 8; ++i) {
        Box3 child = b;
        for (int a = 0; a < 3; ++a) ((i >> a) & 1 ? child.lo[a] : child.hi[a]) = mid[a];
        boxes.push_back(child);
      }
      continue;
    }
    boxes.push_back(b);
  }
  return boxes;
}

// Brute force: along each sampled pixel's ray, the boxes it passes through
// (a positive length) must come in increasing order of the global order.
void expectPerPixelOrder(const View& view, const std::vector<Box3>& boxes) {
  const CameraRays rays(view);
  std::vector<PixelRect> rects;
  for (const Box3& b : boxes) rects.push_back(rays.screenRect(b));
  const std::optional<std::vector<std::size_t>> order = tryVisibilityOrder(view, boxes, rects);
  ASSERT_TRUE(order) << toString(view);
  ASSERT_EQ(order->size(), boxes.size());
  std::vector<std::size_t> rank(boxes.size());
  for (std::size_t i = 0; i < order->size(); ++i) rank[(*order)[i]] = i;
  std::vector<std::size_t> all(boxes.size());
  std::iota(all.begin(), all.end(), std::size_t{0});
  for (int y = 0; y < view.height; y += 2)
    for (int x = 0; x < view.width; x += 2) {
      const Ray ray = rays.throughPixel(x, y);
      std::size_t previous = SIZE_MAX;
      for (std::size_t b : boxesAlongRay(ray, boxes, all)) {
        double t0, t1;
        intersect(ray, boxes[b], t0, t1);
        if (std::min(t1, Box3::kInf) - std::max(t0, 0.0) < 1e-9) continue;  // grazes a face or edge: no samples
        if (previous != SIZE_MAX) {
          ASSERT_LT(rank[previous], rank[b]) << toString(view) << " pixel " << x << "," << y << ": " << previous
                                             << " " << toString(boxes[previous]) << " is met before " << b << " "
                                             << toString(boxes[b]);
        }
        previous = b;
      }
    }
}

TEST(VisibilityOrder, RandomDecompositionsAndCamerasAgreeWithPerPixelDepthSorting) {
  std::mt19937 rng(20261212);
  std::uniform_real_distribution<double> inside(-0.95, 0.95), outside(2.0, 4.0), sign(-1, 1);
  for (int trial = 0; trial < 12; ++trial) {
    const std::vector<Box3> boxes = randomDecomposition(rng);
    const auto farPoint = [&] {
      Vec3 d{sign(rng), sign(rng), sign(rng)};
      return outside(rng) * normalize(d);
    };
    const Vec3 in{inside(rng), inside(rng), inside(rng)};
    // On a lattice plane (a face of many bricks) and on a lattice corner.
    const Vec3 onFace{std::round(in.x * 8) / 8, in.y, in.z};
    const Vec3 onCorner{std::round(in.x * 8) / 8, std::round(in.y * 8) / 8, std::round(in.z * 8) / 8};
    expectPerPixelOrder(viewFrom(Projection::Perspective, farPoint()), boxes);
    expectPerPixelOrder(viewFrom(Projection::Orthographic, farPoint()), boxes);
    expectPerPixelOrder(viewFrom(Projection::Perspective, in), boxes);
    expectPerPixelOrder(viewFrom(Projection::Perspective, onFace), boxes);
    expectPerPixelOrder(viewFrom(Projection::Perspective, onCorner), boxes);
    for (Projection p : {Projection::LonLat, Projection::NorthPole, Projection::SouthPole, Projection::Sphere})
      expectPerPixelOrder(viewFrom(p, in), boxes);
  }
}

TEST(VisibilityOrder, ScalesToTheHundredThousandBricksOfTheSrendConfiguration) {
  // 48^3 = 110,592 bricks (the paper's worker count): the free-cut partition
  // orders them without the O(n^2) pairs. Checked on a few rays.
  std::vector<Box3> boxes;
  constexpr int n = 48;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        boxes.push_back({{-1 + 2.0 * i / n, -1 + 2.0 * j / n, -1 + 2.0 * k / n},
                         {-1 + 2.0 * (i + 1) / n, -1 + 2.0 * (j + 1) / n, -1 + 2.0 * (k + 1) / n}});
  View view = viewFrom(Projection::Perspective, {0.013, -0.21, 0.37});
  view.width = view.height = 8;
  const std::vector<PixelRect> rects(boxes.size(), PixelRect{0, 0, 8, 8});
  const std::vector<std::size_t> order = visibilityOrder(view, boxes, rects);
  ASSERT_EQ(order.size(), boxes.size());
  EXPECT_TRUE(boxes[order.front()].contains(view.camera.eye));
  // A permutation, and every ray meets the bricks it crosses in that order
  // (the brick of a point is found by index on this regular lattice).
  std::vector<std::size_t> rank(boxes.size(), SIZE_MAX);
  for (std::size_t i = 0; i < order.size(); ++i) {
    ASSERT_EQ(rank[order[i]], SIZE_MAX) << "brick " << order[i] << " is listed twice";
    rank[order[i]] = i;
  }
  const CameraRays rays(view);
  const auto cellOf = [](double x) { return std::clamp(static_cast<int>(std::floor((x + 1) * n / 2)), 0, n - 1); };
  int crossings = 0;
  for (int y = 0; y < view.height; ++y)
    for (int x = 0; x < view.width; ++x) {
      const Ray ray = rays.throughPixel(x, y);
      std::size_t previous = SIZE_MAX;
      for (double t = 0; t < 4; t += 0.004) {
        const Vec3 p = ray.origin + t * ray.direction;
        if (std::abs(p.x) >= 1 || std::abs(p.y) >= 1 || std::abs(p.z) >= 1) break;
        const auto b = static_cast<std::size_t>(cellOf(p.x) + n * (cellOf(p.y) + n * cellOf(p.z)));
        if (b == previous) continue;
        if (previous != SIZE_MAX) {
          ++crossings;
          ASSERT_LT(rank[previous], rank[b]) << "pixel " << x << "," << y << ": brick " << previous << " is met before "
                                             << b;
        }
        previous = b;
      }
    }
  EXPECT_GT(crossings, 64 * 20) << "the rays cross many bricks each";
}

// Three bricks that hide each other in a cycle seen from (-3, -3, -3): A is
// in front of B (split along x), B of C (along y), C of A (along z). No
// global order exists; finish orders each pixel along its own ray.
// A pinwheel: four bricks around a centre one, so no axis plane separates
// any of them from the rest (no free cut): the order must come from the
// pairwise separating planes, and it exists for these eyes.
TEST(VisibilityOrder, APinwheelWithoutAFreeCutIsOrderedPairwise) {
  const auto box = [](double x0, double x1, double y0, double y1) { return Box3{{x0 - 1.5, y0 - 1.5, 0}, {x1 - 1.5, y1 - 1.5, 1}}; };
  const std::vector<Box3> boxes{box(0, 2, 0, 1), box(2, 3, 0, 2), box(1, 3, 2, 3), box(0, 1, 1, 3), box(1, 2, 1, 2)};
  // No plane x, y or z = c with c strictly inside the pinwheel's extent
  // leaves every brick on one side of it.
  for (int a = 0; a < 2; ++a)
    for (double c = -1.4; c < 1.5; c += 0.1) {
      bool cutsABrick = false;
      for (const Box3& b : boxes) cutsABrick = cutsABrick || (b.lo[a] < c - 1e-9 && b.hi[a] > c + 1e-9);
      EXPECT_TRUE(cutsABrick) << "axis " << a << " at " << c << " is a free cut";
    }
  int overlapping = 0;  // pixels where bricks hide one another: the order matters there
  const std::vector<std::size_t> all{0, 1, 2, 3, 4};
  for (const Vec3 eye : {Vec3{4, -3, 2.5}, Vec3{-3.5, 2, 3}, Vec3{0.3, -4, 1.2}, Vec3{-2.6, -2.9, 0.7}}) {
    View v = viewFrom(Projection::Perspective, eye);
    v.camera.verticalFovDegrees = 60;
    expectPerPixelOrder(v, boxes);
    const CameraRays rays(v);
    for (int y = 0; y < v.height; ++y)
      for (int x = 0; x < v.width; ++x) overlapping += boxesAlongRay(rays.throughPixel(x, y), boxes, all).size() >= 2;
    v.camera.projection = Projection::Orthographic;
    expectPerPixelOrder(v, boxes);
  }
  EXPECT_GT(overlapping, 400);
}

TEST(VisibilityOrder, CyclicBricksAreCompositedPerPixel) {
  const std::vector<Box3> boxes{{{0, 0, 1}, {1, 2, 2}}, {{1, 0, 0}, {2, 1, 2}}, {{0, 1, 0}, {2, 2, 1}}};
  View view;
  view.camera.eye = {-3, -3, -3};
  view.camera.lookAt = {1, 1, 1};
  view.camera.verticalFovDegrees = 40;
  view.width = view.height = 48;
  const std::vector<PixelRect> rects(3, PixelRect{0, 0, 48, 48});
  EXPECT_FALSE(tryVisibilityOrder(view, boxes, rects));
  KILN_EXPECT_THROW_WITH(visibilityOrder(view, boxes, rects), Error, ::testing::HasSubstr("cycle"));

  // Each brick paints the pixels whose rays cross it, in its own colour.
  const CameraRays rays(view);
  const PremultipliedRgba colours[3] = {{0.6f, 0, 0, 0.6f}, {0, 0.5f, 0, 0.5f}, {0, 0, 0.7f, 0.7f}};
  std::vector<PartialPlane> partials(3);
  for (std::size_t b = 0; b < 3; ++b) {
    partials[b].brickBox = boxes[b];
    partials[b].brickId = static_cast<std::uint32_t>(b);
    partials[b].rect = rects[b];
    partials[b].pixels.assign(48 * 48, {});
    for (int y = 0; y < 48; ++y)
      for (int x = 0; x < 48; ++x) {
        double t0, t1;
        if (intersect(rays.throughPixel(x, y), boxes[b], t0, t1) && t1 - t0 > 1e-9) partials[b].at(x, y) = colours[b];
      }
  }
  CompositeStats stats;
  const RgbaImage image = compositeView(view, MemoryFeed(partials), {}, &stats);
  EXPECT_TRUE(stats.perPixelOrder);
  // Reference: each pixel's bricks sorted by the middle of the ray's interval
  // inside them (disjoint intervals: the same order as their entries).
  int cyclicPixels = 0;
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 48; ++x) {
      const Ray ray = rays.throughPixel(x, y);
      std::vector<std::pair<double, std::size_t>> met;
      for (std::size_t b = 0; b < 3; ++b) {
        double t0, t1;
        if (intersect(ray, boxes[b], t0, t1) && t1 - t0 > 1e-9) met.push_back({0.5 * (t0 + t1), b});
      }
      std::sort(met.begin(), met.end());
      PremultipliedRgba expected{};
      for (const auto& [t, b] : met) expected = over(expected, partials[b].at(x, y));
      cyclicPixels += met.size() >= 2;
      const PremultipliedRgba got = image.at(x, y);
      ASSERT_NEAR(got.r, expected.r, 1e-6) << x << "," << y;
      ASSERT_NEAR(got.g, expected.g, 1e-6) << x << "," << y;
      ASSERT_NEAR(got.b, expected.b, 1e-6) << x << "," << y;
      ASSERT_NEAR(got.a, expected.a, 1e-6) << x << "," << y;
    }
  EXPECT_GT(cyclicPixels, 100);  // the bricks really overlap on screen

  // A band of rows holds only the partials that touch it, cycle or not: a
  // fourth brick below the band is not read.
  PartialPlane below;
  below.brickBox = {{5, 5, 5}, {6, 6, 6}};
  below.brickId = 3;
  below.rect = {0, 40, 48, 48};
  below.pixels.assign(48 * 8, {0.1f, 0.1f, 0.1f, 0.1f});
  partials.push_back(below);
  CompositeOptions band;
  band.region = {0, 0, 48, 20};
  CompositeStats bandStats;
  const RgbaImage top = compositeView(view, MemoryFeed(partials), band, &bandStats);
  EXPECT_TRUE(bandStats.perPixelOrder);
  EXPECT_EQ(bandStats.partials, 3u);
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 48; ++x) ASSERT_EQ(top.at(x, y), image.at(x, y)) << x << "," << y;
}

}  // namespace
}  // namespace kiln::finish
