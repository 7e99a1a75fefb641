// SPDX-License-Identifier: Apache-2.0
// Classification tables: transfer-function entries made premultiplied and
// corrected for the view's step once per prepared brick.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "kiln/core/pixel.h"
#include "kiln/render/transfer_function.h"

namespace kiln::render::raycast {

// 1 - (1 - a)^e, exact for tiny and huge e: -expm1(e * log1p(-a)).
inline float correctedAlpha(double a, double exponent) {
  a = std::clamp(a, 0.0, 1.0);
  return a >= 1.0 ? 1.0f : static_cast<float>(-std::expm1(exponent * std::log1p(-a)));
}

// Premultiplied, step-corrected entries, linearly interpolated by position.
class CorrectedTable {
 public:
  void add(StraightRgba c, double exponent) {
    const float alpha = correctedAlpha(c.a, exponent);
    entries_.push_back({alpha * c.r, alpha * c.g, alpha * c.b, alpha});
  }
  // `factor` entries per entry, linearly interpolated: a nearest lookup in
  // the result is within 1/(2 factor) of an entry step of the interpolation.
  CorrectedTable refined(int factor) const {
    CorrectedTable fine;
    for (std::size_t i = 0; i + 1 < entries_.size(); ++i)
      for (int s = 0; s < factor; ++s) {
        const float w = static_cast<float>(s) / static_cast<float>(factor);
        const PremultipliedRgba &p = entries_[i], &q = entries_[i + 1];
        fine.entries_.push_back({p.r + w * (q.r - p.r), p.g + w * (q.g - p.g), p.b + w * (q.b - p.b), p.a + w * (q.a - p.a)});
      }
    fine.entries_.push_back(entries_.back());
    return fine;
  }
  std::size_t size() const { return entries_.size(); }
  const float* data() const { return &entries_.front().r; }  // r, g, b, a per entry
  // The entry nearest to pos in [0, size - 1]: one load per channel (the
  // tables are fine enough that interpolating between entries buys nothing).
  const PremultipliedRgba& at(float pos) const { return entries_[static_cast<std::size_t>(pos + 0.5f)]; }

 private:
  std::vector<PremultipliedRgba> entries_;
};

}  // namespace kiln::render::raycast
