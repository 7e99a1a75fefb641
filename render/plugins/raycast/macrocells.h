// SPDX-License-Identifier: Apache-2.0
// Empty-space skipping over blocks of cells whose whole value range classifies
// to alpha 0.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace kiln::render::raycast {


// Empty-space skipping: min/max of the values per block of kSize^3 cells
// (one more cell per axis, as trilinear reads it), marked empty when the
// classification gives alpha 0 over the whole range. A sample whose cell
// lies in an empty block contributes exactly nothing, so skipping it is exact.
class MacrocellGrid {
 public:
  static constexpr int kShift = 2;
  static constexpr int kSize = 1 << kShift;

  template <class T, class Transparent>
  MacrocellGrid(const T* values, const std::array<std::int64_t, 3>& alloc, const Transparent& transparent) {
    for (int a = 0; a < 3; ++a) count_[a] = std::max<std::int64_t>(1, (alloc[a] - 1 + kSize - 1) / kSize);
    empty_.assign(static_cast<std::size_t>(count_[0] * count_[1] * count_[2]) + 4, 0);
    const std::int64_t sy = alloc[0], sz = alloc[0] * alloc[1];
#pragma omp parallel for collapse(2) schedule(static)
    for (std::int64_t mz = 0; mz < count_[2]; ++mz)
      for (std::int64_t my = 0; my < count_[1]; ++my)
        for (std::int64_t mx = 0; mx < count_[0]; ++mx) {
          float lo = std::numeric_limits<float>::infinity(), hi = -lo;
          for (std::int64_t z = mz * kSize; z <= std::min((mz + 1) * kSize, alloc[2] - 1); ++z)
            for (std::int64_t y = my * kSize; y <= std::min((my + 1) * kSize, alloc[1] - 1); ++y)
              for (std::int64_t x = mx * kSize; x <= std::min((mx + 1) * kSize, alloc[0] - 1); ++x) {
                const float v = static_cast<float>(values[x + y * sy + z * sz]);
                if (std::isnan(v)) continue;
                lo = std::min(lo, v), hi = std::max(hi, v);
              }
          empty_[static_cast<std::size_t>(mx + count_[0] * (my + count_[1] * mz))] = lo > hi || transparent(lo, hi);
        }
  }

  const std::uint8_t* flags() const { return empty_.data(); }  // padded: 4-byte gathers stay inside
  const std::int64_t (&counts() const)[3] { return count_; }

  // The block of local position u, and whether it is empty.
  bool emptyAt(const float (&u)[3], std::int64_t (&m)[3]) const {
    for (int a = 0; a < 3; ++a) {
      std::int64_t i = static_cast<std::int64_t>(u[a]);
      if (static_cast<float>(i) > u[a]) --i;
      m[a] = std::clamp<std::int64_t>(i < 0 ? 0 : i / kSize, 0, count_[a] - 1);
    }
    return empty_[static_cast<std::size_t>(m[0] + count_[0] * (m[1] + count_[1] * m[2]))];
  }

  // Samples u + j du, j = 0, 1, ..., that surely stay in block m (at least 1).
  std::int64_t stepsInside(const float (&u)[3], const float (&du)[3], const std::int64_t (&m)[3]) const {
    float steps = std::numeric_limits<float>::infinity();
    for (int a = 0; a < 3; ++a) {
      if (du[a] > 0) steps = std::min(steps, (static_cast<float>((m[a] + 1) * kSize) - u[a]) / du[a]);
      else if (du[a] < 0) steps = std::min(steps, (u[a] - static_cast<float>(m[a] * kSize)) / -du[a]);
    }
    // A margin keeps float rounding from stepping over a sample of the next block.
    return std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(std::min(steps, 1e9f) - 1e-3f)));
  }

 private:
  std::int64_t count_[3];
  std::vector<std::uint8_t> empty_;
};

}  // namespace kiln::render::raycast
