// SPDX-License-Identifier: Apache-2.0
#include "kiln_test.h"

#include <limits>

namespace kiln::testing {

float maxDifference(const RgbaImage& a, const RgbaImage& b) {
  constexpr float kInf = std::numeric_limits<float>::infinity();
  if (a.width != b.width || a.height != b.height || a.pixels.size() != b.pixels.size()) return kInf;
  float worst = 0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) {
    const PremultipliedRgba &p = a.pixels[i], &q = b.pixels[i];
    if (!isFinite(p) || !isFinite(q)) return kInf;
    worst = std::max({worst, std::abs(p.r - q.r), std::abs(p.g - q.g), std::abs(p.b - q.b), std::abs(p.a - q.a)});
  }
  return worst;
}

}  // namespace kiln::testing
