// SPDX-License-Identifier: Apache-2.0
// Premultiplied RGBA and the "over" operator every stage composites with.
#pragma once

#include <cmath>

namespace kiln {

// Colour already multiplied by alpha: r, g, b <= a for a physically valid pixel.
struct PremultipliedRgba {
  float r = 0, g = 0, b = 0, a = 0;
  friend constexpr bool operator==(const PremultipliedRgba&, const PremultipliedRgba&) = default;
};

// Front-to-back "over": front + (1 - front.a) * back. Associative, so any
// tree of composites gives the same pixel as one sequential pass.
constexpr PremultipliedRgba over(PremultipliedRgba front, PremultipliedRgba back) {
  const float t = 1.0f - front.a;
  return {front.r + t * back.r, front.g + t * back.g, front.b + t * back.b, front.a + t * back.a};
}

// A pixel with a NaN or infinite channel becomes transparent black, so no
// NaN escapes into a finished image.
inline bool isFinite(PremultipliedRgba p) {
  return std::isfinite(p.r) && std::isfinite(p.g) && std::isfinite(p.b) && std::isfinite(p.a);
}

}  // namespace kiln
