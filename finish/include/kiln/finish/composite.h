// SPDX-License-Identifier: Apache-2.0
// Compositing partial planes into a full image, and finishing that image.
#pragma once

#include <vector>

#include "kiln/core/partial_plane.h"
#include "kiln/core/view.h"

namespace kiln::finish {

// Accumulates the partials, given front to back, with "over" into a
// transparent full-frame image of the view's size. Partials must lie inside
// the image (the dump reader checks this).
RgbaImage compositeFrontToBack(const View& view, const std::vector<const PartialPlane*>& frontToBack);

// Composites `image` over the view's background in place and replaces any
// non-finite pixel by the background. Returns how many pixels were replaced.
long long finishOverBackground(const View& view, RgbaImage& image);

}  // namespace kiln::finish
