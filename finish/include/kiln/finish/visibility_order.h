// SPDX-License-Identifier: Apache-2.0
// The order in which partial planes must be composited: front to back as
// seen from the view's camera. The algorithm, and why it is exact, is in
// docs/VISIBILITY_ORDER.md.
#pragma once

#include <cstddef>
#include <optional>
#include <vector>

#include "kiln/core/camera_rays.h"
#include "kiln/core/geometry.h"
#include "kiln/core/view.h"

namespace kiln::finish {

// Indices of `boxes` front to back, or nullopt when no single order exists
// for this view (a cyclic overlap, impossible for grids and k-d trees but
// possible for hand-made layouts). Boxes must not overlap; half-open boxes
// may share faces; missing bricks and AMR levels of any size are fine.
//
// First a binary space partition by free cuts (axis-aligned planes that cut
// no box): the side holding the eye (orthographic: the side the rays come
// from) goes first. O(n log^2 n) for grids, k-d trees and AMR patches. Where
// a group of boxes has no free cut, pairs whose screen rectangles overlap are
// ordered by a separating plane and sorted topologically.
std::optional<std::vector<std::size_t>> tryVisibilityOrder(const View& view, const std::vector<Box3>& boxes,
                                                           const std::vector<PixelRect>& rects);

// As tryVisibilityOrder; throws Error naming the view when there is a cycle.
std::vector<std::size_t> visibilityOrder(const View& view, const std::vector<Box3>& boxes,
                                         const std::vector<PixelRect>& rects);

// +1 when `a` may hide `b`, -1 when `b` may hide `a`, 0 when no ray meets both.
int occlusionBetween(const View& view, const Box3& a, const Box3& b);

// The exact per-pixel order: of `candidates`, the boxes the ray meets,
// nearest entry first (disjoint convex boxes meet a ray in disjoint
// intervals). The fallback for cyclic layouts, and the tests' brute force.
std::vector<std::size_t> boxesAlongRay(const Ray& ray, const std::vector<Box3>& boxes,
                                       const std::vector<std::size_t>& candidates);

}  // namespace kiln::finish
