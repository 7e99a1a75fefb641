// SPDX-License-Identifier: Apache-2.0
#include "kiln/finish/visibility_order.h"

#include <queue>

#include <fmt/format.h>

#include "kiln/core/error.h"

namespace kiln::finish {
namespace {

Vec3 viewDirection(const View& view) { return normalize(view.camera.lookAt - view.camera.eye); }

// How far the box is from the camera, for tie-breaking only.
double depthOf(const View& view, const Box3& box) {
  if (view.camera.projection != Projection::Orthographic) return distanceToBox(view.camera.eye, box);
  const Vec3 d = viewDirection(view);
  double nearest = Box3::kInf;
  for (int i = 0; i < 8; ++i) nearest = std::min(nearest, dot(box.corner(i) - view.camera.eye, d));
  return nearest;
}

}  // namespace

int occlusionBetween(const View& view, const Box3& a, const Box3& b) {
  // A ray that meets a and then b crosses every plane separating them from
  // a's side to b's; so all separating planes must agree, or no ray meets both.
  // Every camera but the orthographic one casts its rays from the eye.
  const bool perspective = view.camera.projection != Projection::Orthographic;
  const Vec3 eye = view.camera.eye, dir = viewDirection(view);
  int votesA = 0, votesB = 0;
  for (int axis = 0; axis < 3; ++axis) {
    // Normalize to: `low` below `high` along this axis.
    int sign;
    double lowTop, highBottom;
    if (a.hi[axis] <= b.lo[axis]) {
      sign = +1, lowTop = a.hi[axis], highBottom = b.lo[axis];
    } else if (b.hi[axis] <= a.lo[axis]) {
      sign = -1, lowTop = b.hi[axis], highBottom = a.lo[axis];
    } else {
      continue;
    }
    int lowInFront = 0;  // +1 low in front, -1 high in front
    if (perspective) {
      if (eye[axis] <= lowTop) lowInFront = +1;
      else if (eye[axis] >= highBottom) lowInFront = -1;
    } else {
      if (dir[axis] > 0) lowInFront = +1;
      else if (dir[axis] < 0) lowInFront = -1;
    }
    const int aInFront = sign * lowInFront;
    if (aInFront > 0) ++votesA;
    if (aInFront < 0) ++votesB;
  }
  if (votesA > 0 && votesB == 0) return +1;
  if (votesB > 0 && votesA == 0) return -1;
  return 0;
}

std::vector<std::size_t> visibilityOrder(const View& view, const std::vector<Box3>& boxes,
                                         const std::vector<PixelRect>& rects) {
  const std::size_t n = boxes.size();
  if (rects.size() != n)
    throw InvalidArgument(fmt::format("view {}: {} boxes but {} rects", view.id, n, rects.size()));

  // Edges "i is in front of j" between boxes whose footprints overlap.
  std::vector<std::vector<std::size_t>> behind(n);
  std::vector<std::size_t> inDegree(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      if (!rects[i].overlaps(rects[j])) continue;
      const int o = occlusionBetween(view, boxes[i], boxes[j]);
      if (o > 0) behind[i].push_back(j), ++inDegree[j];
      if (o < 0) behind[j].push_back(i), ++inDegree[i];
    }

  // Kahn's algorithm, nearest box first among those ready.
  std::vector<double> depth(n);
  for (std::size_t i = 0; i < n; ++i) depth[i] = depthOf(view, boxes[i]);
  using Entry = std::pair<double, std::size_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> ready;
  for (std::size_t i = 0; i < n; ++i)
    if (inDegree[i] == 0) ready.push({depth[i], i});
  std::vector<std::size_t> order;
  order.reserve(n);
  while (!ready.empty()) {
    const std::size_t i = ready.top().second;
    ready.pop();
    order.push_back(i);
    for (std::size_t j : behind[i])
      if (--inDegree[j] == 0) ready.push({depth[j], j});
  }
  if (order.size() != n)
    throw Error(fmt::format("view {} '{}': the bricks' visibility order has a cycle ({} of {} bricks ordered); "
                            "expected a decomposition into a grid or k-d tree",
                            view.id, view.name, order.size(), n));
  return order;
}

}  // namespace kiln::finish
