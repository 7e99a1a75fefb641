// SPDX-License-Identifier: Apache-2.0
#include "kiln/finish/visibility_order.h"

#include <algorithm>
#include <numeric>
#include <queue>

#include <fmt/format.h>

#include "kiln/core/error.h"

namespace kiln::finish {
namespace {

Vec3 viewDirection(const View& view) { return normalize(view.camera.lookAt - view.camera.eye); }

// Every camera but the orthographic one casts its rays from the eye.
bool raysFromEye(const View& view) { return view.camera.projection != Projection::Orthographic; }

// How far the box is from the camera, for tie-breaking only.
double depthOf(const View& view, const Box3& box) {
  if (raysFromEye(view)) return distanceToBox(view.camera.eye, box);
  const Vec3 d = viewDirection(view);
  double nearest = Box3::kInf;
  for (int i = 0; i < 8; ++i) nearest = std::min(nearest, dot(box.corner(i) - view.camera.eye, d));
  return nearest;
}

// A plane x[axis] = at with every box of `low` below it and of `high` above.
struct FreeCut {
  int axis = -1;
  double at = 0;
  std::vector<std::size_t> low, high;
};

class Orderer {
 public:
  Orderer(const View& view, const std::vector<Box3>& boxes, const std::vector<PixelRect>& rects)
      : view_(view), boxes_(boxes), rects_(rects), fromEye_(raysFromEye(view)), dir_(viewDirection(view)) {}

  // Appends `ids` front to back to `out`; false on a cycle.
  bool order(std::vector<std::size_t> ids, std::vector<std::size_t>& out) const {
    while (true) {
      if (ids.size() <= 1) {
        out.insert(out.end(), ids.begin(), ids.end());
        return true;
      }
      std::optional<FreeCut> cut = findFreeCut(ids);
      if (!cut) return orderByPairs(ids, out);
      // A ray meeting both sides crosses the plane once, from the eye's side.
      const bool lowFirst = fromEye_ ? view_.camera.eye[cut->axis] < cut->at : dir_[cut->axis] >= 0;
      std::vector<std::size_t>& first = lowFirst ? cut->low : cut->high;
      std::vector<std::size_t>& second = lowFirst ? cut->high : cut->low;
      if (!order(std::move(first), out)) return false;
      ids = std::move(second);  // the far side: iterate, not recurse
    }
  }

 private:
  // The most balanced free cut over the three axes, if any.
  std::optional<FreeCut> findFreeCut(const std::vector<std::size_t>& ids) const {
    const std::size_t m = ids.size();
    std::optional<FreeCut> best;
    std::size_t bestImbalance = m;
    std::vector<std::size_t> sorted = ids;
    for (int axis = 0; axis < 3; ++axis) {
      std::sort(sorted.begin(), sorted.end(), [&](std::size_t a, std::size_t b) {
        return boxes_[a].lo[axis] < boxes_[b].lo[axis] || (boxes_[a].lo[axis] == boxes_[b].lo[axis] && a < b);
      });
      double reach = -Box3::kInf;  // the highest top among the first k boxes
      std::size_t bestK = 0;
      std::size_t axisImbalance = m;
      for (std::size_t k = 1; k < m; ++k) {
        reach = std::max(reach, boxes_[sorted[k - 1]].hi[axis]);
        if (reach > boxes_[sorted[k]].lo[axis]) continue;
        const std::size_t imbalance = k * 2 > m ? k * 2 - m : m - k * 2;
        if (imbalance < axisImbalance) axisImbalance = imbalance, bestK = k;
      }
      if (bestK == 0 || axisImbalance >= bestImbalance) continue;
      bestImbalance = axisImbalance;
      FreeCut cut;
      cut.axis = axis;
      cut.at = boxes_[sorted[bestK]].lo[axis];
      cut.low.assign(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(bestK));
      cut.high.assign(sorted.begin() + static_cast<std::ptrdiff_t>(bestK), sorted.end());
      best = std::move(cut);
      if (bestImbalance <= 1) break;
    }
    return best;
  }

  // No free cut: order every overlapping pair by a separating plane, then
  // sort topologically, nearest first among the ready ones.
  bool orderByPairs(const std::vector<std::size_t>& ids, std::vector<std::size_t>& out) const {
    const std::size_t n = ids.size();
    std::vector<std::vector<std::size_t>> behind(n);
    std::vector<std::size_t> inDegree(n, 0);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j) {
        if (!rects_[ids[i]].overlaps(rects_[ids[j]])) continue;
        const int o = occlusionBetween(view_, boxes_[ids[i]], boxes_[ids[j]]);
        if (o > 0) behind[i].push_back(j), ++inDegree[j];
        if (o < 0) behind[j].push_back(i), ++inDegree[i];
      }
    using Entry = std::pair<double, std::size_t>;
    std::priority_queue<Entry, std::vector<Entry>, std::greater<>> ready;
    for (std::size_t i = 0; i < n; ++i)
      if (inDegree[i] == 0) ready.push({depthOf(view_, boxes_[ids[i]]), i});
    std::size_t emitted = 0;
    while (!ready.empty()) {
      const std::size_t i = ready.top().second;
      ready.pop();
      out.push_back(ids[i]);
      ++emitted;
      for (std::size_t j : behind[i])
        if (--inDegree[j] == 0) ready.push({depthOf(view_, boxes_[ids[j]]), j});
    }
    return emitted == n;
  }

  const View& view_;
  const std::vector<Box3>& boxes_;
  const std::vector<PixelRect>& rects_;
  bool fromEye_;
  Vec3 dir_;
};

}  // namespace

int occlusionBetween(const View& view, const Box3& a, const Box3& b) {
  // A ray that meets a and then b crosses every plane separating them from
  // a's side to b's; so all separating planes must agree, or no ray meets both.
  const bool fromEye = raysFromEye(view);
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
    if (fromEye) {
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

std::optional<std::vector<std::size_t>> tryVisibilityOrder(const View& view, const std::vector<Box3>& boxes,
                                                           const std::vector<PixelRect>& rects) {
  if (rects.size() != boxes.size())
    throw InvalidArgument(fmt::format("view {}: {} boxes but {} rects", view.id, boxes.size(), rects.size()));
  std::vector<std::size_t> ids(boxes.size());
  std::iota(ids.begin(), ids.end(), std::size_t{0});
  std::vector<std::size_t> order;
  order.reserve(boxes.size());
  if (!Orderer(view, boxes, rects).order(std::move(ids), order)) return std::nullopt;
  return order;
}

std::vector<std::size_t> visibilityOrder(const View& view, const std::vector<Box3>& boxes,
                                         const std::vector<PixelRect>& rects) {
  std::optional<std::vector<std::size_t>> order = tryVisibilityOrder(view, boxes, rects);
  if (!order)
    throw Error(fmt::format("view {} '{}': the {} bricks' visibility order has a cycle; expected a decomposition "
                            "into a grid or k-d tree (finish falls back to a per-pixel order)",
                            view.id, view.name, boxes.size()));
  return *std::move(order);
}

std::vector<std::size_t> boxesAlongRay(const Ray& ray, const std::vector<Box3>& boxes,
                                       const std::vector<std::size_t>& candidates) {
  std::vector<std::pair<double, std::size_t>> hits;
  for (std::size_t i : candidates) {
    double tEnter, tExit;
    if (intersect(ray, boxes[i], tEnter, tExit) && tExit > 0) hits.push_back({std::max(tEnter, 0.0), i});
  }
  std::sort(hits.begin(), hits.end());
  std::vector<std::size_t> out;
  out.reserve(hits.size());
  for (const auto& [t, i] : hits) out.push_back(i);
  return out;
}

}  // namespace kiln::finish
