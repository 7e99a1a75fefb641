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
// Each block's flag byte also holds its step level (step_levels.h) in bits
// 1-2: what the classifier's callback returns for the block's range,
// lowered to the least of the 27 blocks around it.
class MacrocellGrid {
 public:
  static constexpr int kShift = 2;
  static constexpr int kSize = 1 << kShift;

  // Separable: a block's range is the range over its kSize + 1 planes of the
  // ranges over their kSize + 1 rows of the ranges along x, so a cell is read
  // about 5/4 times instead of (5/4)^3, into small per-thread buffers (one
  // slab of blocks at a time). NaN (missing) cells are ignored: `v < lo` is
  // false for them.
  static constexpr std::uint8_t kEmpty = 1;
  static constexpr int kLevelShift = 1;

  // `flagsOf(lo, hi, block)`: kEmpty | level << kLevelShift for block
  // (x, y, z indices) and its value range.
  template <class T, class FlagsOf>
  MacrocellGrid(const T* values, const std::array<std::int64_t, 3>& alloc, const FlagsOf& flagsOf) {
    for (int a = 0; a < 3; ++a) count_[a] = std::max<std::int64_t>(1, (alloc[a] - 1 + kSize - 1) / kSize);
    const std::int64_t nx = alloc[0], ny = alloc[1], nz = alloc[2], bx = count_[0], by = count_[1], bz = count_[2];
    const auto span = [](std::int64_t block, std::int64_t cells) {
      return std::pair{block * kSize, std::min((block + 1) * kSize, cells - 1)};
    };
    empty_.assign(static_cast<std::size_t>(bx * by * bz) + 4, 0);
    constexpr float kInf = std::numeric_limits<float>::infinity();
#pragma omp parallel
    {
      std::vector<float> rowLo(static_cast<std::size_t>(bx * ny)), rowHi(rowLo.size());
      std::vector<float> lo(static_cast<std::size_t>(bx * by)), hi(lo.size());
#pragma omp for schedule(static)
      for (std::int64_t mz = 0; mz < bz; ++mz) {
        std::fill(lo.begin(), lo.end(), kInf);
        std::fill(hi.begin(), hi.end(), -kInf);
        const auto [z0, z1] = span(mz, nz);
        for (std::int64_t z = z0; z <= z1; ++z) {
          // Along x, for every row of plane z.
          for (std::int64_t y = 0; y < ny; ++y) {
            const T* v = values + (y + ny * z) * nx;
            for (std::int64_t mx = 0; mx < bx; ++mx) {
              const auto [x0, x1] = span(mx, nx);
              float l = kInf, h = -kInf;
              for (std::int64_t x = x0; x <= x1; ++x) {
                const float c = static_cast<float>(v[x]);
                l = c < l ? c : l;
                h = c > h ? c : h;
              }
              rowLo[static_cast<std::size_t>(y * bx + mx)] = l, rowHi[static_cast<std::size_t>(y * bx + mx)] = h;
            }
          }
          // Along y, into the slab's blocks.
          for (std::int64_t my = 0; my < by; ++my) {
            const auto [y0, y1] = span(my, ny);
            float* bl = lo.data() + my * bx;
            float* bh = hi.data() + my * bx;
            for (std::int64_t y = y0; y <= y1; ++y) {
              const float* l = rowLo.data() + y * bx;
              const float* h = rowHi.data() + y * bx;
              for (std::int64_t mx = 0; mx < bx; ++mx) bl[mx] = std::min(bl[mx], l[mx]), bh[mx] = std::max(bh[mx], h[mx]);
            }
          }
        }
        for (std::size_t i = 0; i < lo.size(); ++i)
          if (lo[i] > hi[i]) {
            empty_[static_cast<std::size_t>(mz * bx * by) + i] = kEmpty;
          } else {
            const std::int64_t block[3] = {static_cast<std::int64_t>(i) % bx, static_cast<std::int64_t>(i) / bx, mz};
            empty_[static_cast<std::size_t>(mz * bx * by) + i] = flagsOf(lo[i], hi[i], block);
          }
      }
    }
    lowerLevelsToNeighbours();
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
    return empty_[index(m)] & kEmpty;
  }
  // Block m's step level (0 without an error budget).
  int levelOf(const std::int64_t (&m)[3]) const { return empty_[index(m)] >> kLevelShift; }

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
  std::size_t index(const std::int64_t (&m)[3]) const {
    return static_cast<std::size_t>(m[0] + count_[0] * (m[1] + count_[1] * m[2]));
  }

  void lowerLevelsToNeighbours() {
    if (std::none_of(empty_.begin(), empty_.end(), [](std::uint8_t f) { return f >> kLevelShift; })) return;
    const std::vector<std::uint8_t> raw = empty_;
    const std::int64_t bx = count_[0], by = count_[1], bz = count_[2];
    for (std::int64_t z = 0; z < bz; ++z)
      for (std::int64_t y = 0; y < by; ++y)
        for (std::int64_t x = 0; x < bx; ++x) {
          int level = raw[static_cast<std::size_t>(x + bx * (y + by * z))] >> kLevelShift;
          for (std::int64_t k = std::max<std::int64_t>(z - 1, 0); k <= std::min(z + 1, bz - 1); ++k)
            for (std::int64_t j = std::max<std::int64_t>(y - 1, 0); j <= std::min(y + 1, by - 1); ++j)
              for (std::int64_t i = std::max<std::int64_t>(x - 1, 0); i <= std::min(x + 1, bx - 1); ++i)
                level = std::min(level, raw[static_cast<std::size_t>(i + bx * (j + by * k))] >> kLevelShift);
          std::uint8_t& f = empty_[static_cast<std::size_t>(x + bx * (y + by * z))];
          f = static_cast<std::uint8_t>((f & kEmpty) | (level << kLevelShift));
        }
  }

  std::int64_t count_[3];
  std::vector<std::uint8_t> empty_;
};

}  // namespace kiln::render::raycast
