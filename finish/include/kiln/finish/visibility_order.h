// SPDX-License-Identifier: Apache-2.0
// The order in which partial planes must be composited: front to back as
// seen from the view's camera.
#pragma once

#include <cstddef>
#include <vector>

#include "kiln/core/geometry.h"
#include "kiln/core/view.h"

namespace kiln::finish {

// Returns the indices of `boxes` front to back. Boxes must not overlap
// (half-open boxes may share faces). Two boxes are ordered only when their
// screen rectangles overlap; for those, an axis-aligned plane separating the
// boxes and the eye's side of it decide which is in front. Any decomposition
// into a grid or k-d tree is acyclic; a cyclic overlap throws Error naming
// the view. Ties go to the box nearer the eye, then to the lower index, so
// the order is deterministic. O(n^2) pairs: meant for up to ~10^4 boxes.
std::vector<std::size_t> visibilityOrder(const View& view, const std::vector<Box3>& boxes,
                                         const std::vector<PixelRect>& rects);

// +1 when `a` may hide `b`, -1 when `b` may hide `a`, 0 when no ray meets both.
int occlusionBetween(const View& view, const Box3& a, const Box3& b);

}  // namespace kiln::finish
