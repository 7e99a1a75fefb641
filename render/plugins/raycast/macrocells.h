// SPDX-License-Identifier: Apache-2.0
// Empty-space skipping over blocks of cells whose whole value range classifies
// to alpha 0.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

namespace kiln::render::raycast {

// Empty-space skipping: min/max of the values per block of kSize^3 cells
// (one more cell per axis, as trilinear reads it), marked empty when the
// classification gives alpha 0 over the whole range. A sample whose cell
// lies in an empty block contributes exactly nothing, so skipping it is exact.
// Each block's flag byte also holds, above kEmpty, what the classifier's
// callback returns for the block's range: with an error budget its step
// level (step_levels.h), which the classifier then lowers to the least of
// the 27 blocks around it; pre-integrated, an empty block's transparent run.
// Each block also has a leap (findLeaps): how far the cube of blocks just
// like it reaches, so a ray in empty space leaves that cube in one jump,
// not a block at a time.
class MacrocellGrid {
 public:
  static constexpr int kShift = 2;
  static constexpr int kSize = 1 << kShift;

  // Separable, in the order memory is laid out: for each row of blocks, the
  // kSize + 1 rows of its kSize + 1 planes fold into one row of ranges
  // (whole rows, in vectors), then each block takes its kSize + 1 entries of
  // that row. A cell is read about (5/4)^2 times, the repeats from cache.
  // NaN (missing) cells are ignored: `v < lo` is false for them.
  static constexpr std::uint8_t kEmpty = 1;
  // The bits above kEmpty: with an error budget, a block's step level (see
  // lowerLevelsToNeighbours); pre-integrated, an empty block's transparent
  // run of the transfer function (1..kMaxRun, 0: not numbered). Two empty
  // blocks of one run have a range between them that classifies to nothing,
  // so a pre-integrated step from one to the other adds nothing.
  static constexpr int kLevelShift = 1;
  static constexpr int kMaxRun = 127;

  // `flagsOf(lo, hi, block)`: kEmpty | (level or run) << kLevelShift for
  // block (x, y, z indices) and its value range.
  template <class T, class FlagsOf>
  MacrocellGrid(const T* values, const std::array<std::int64_t, 3>& alloc, const FlagsOf& flagsOf) {
    for (int a = 0; a < 3; ++a) count_[a] = std::max<std::int64_t>(1, (alloc[a] - 1 + kSize - 1) / kSize);
    const std::int64_t nx = alloc[0], ny = alloc[1], nz = alloc[2], bx = count_[0], by = count_[1], bz = count_[2];
    const auto span = [](std::int64_t block, std::int64_t cells) {
      return std::pair{block * kSize, std::min((block + 1) * kSize, cells - 1)};
    };
    flags_.assign(static_cast<std::size_t>(bx * by * bz) + 4, 0);
    leaps_.assign(flags_.size(), 0);
    // Integer cells fold as they are (no NaN; 16 bytes to a vector), floats as floats.
    using Fold = std::conditional_t<std::is_integral_v<T>, T, float>;
    const Fold kLow = std::is_integral_v<T> ? std::numeric_limits<Fold>::max() : std::numeric_limits<Fold>::infinity();
    const Fold kHigh = std::is_integral_v<T> ? std::numeric_limits<Fold>::lowest() : -std::numeric_limits<Fold>::infinity();
#pragma omp parallel
    {
      std::vector<Fold> rowLo(static_cast<std::size_t>(nx)), rowHi(rowLo.size());
#pragma omp for schedule(static)
      for (std::int64_t mz = 0; mz < bz; ++mz) {
        const auto [z0, z1] = span(mz, nz);
        for (std::int64_t my = 0; my < by; ++my) {
          const auto [y0, y1] = span(my, ny);
          std::fill(rowLo.begin(), rowLo.end(), kLow);
          std::fill(rowHi.begin(), rowHi.end(), kHigh);
          // The next row of blocks' new rows, asked for now: the fold waits
          // on memory, five planes a plane apart (float prepare of a 256³
          // brick 17.6 -> 14.1 ms median on the Xeon; byte cells unchanged).
          if (my + 1 < by) {
            const std::int64_t nextY0 = y1 + 1, nextY1 = std::min(ny - 1, y1 + kSize);
            for (std::int64_t z = z0; z <= z1; ++z) {
              // Offsets, not a pointer stepped past the end (itself undefined).
              const char* from = reinterpret_cast<const char*>(values + (nextY0 + ny * z) * nx);
              const auto bytes = static_cast<std::ptrdiff_t>((nextY1 + 1 - nextY0) * nx * static_cast<std::int64_t>(sizeof(T)));
              for (std::ptrdiff_t at = 0; at < bytes; at += 64) __builtin_prefetch(from + at);
              __builtin_prefetch(from + bytes - 1);
            }
          }
          for (std::int64_t z = z0; z <= z1; ++z)
            foldRows(values + (y0 + ny * z) * nx, y1 - y0 + 1, nx, rowLo.data(), rowHi.data());
          for (std::int64_t mx = 0; mx < bx; ++mx) {
            const auto [x0, x1] = span(mx, nx);
            float lo = std::numeric_limits<float>::infinity(), hi = -lo;
            for (std::int64_t x = x0; x <= x1; ++x) {
              const auto l = static_cast<float>(rowLo[static_cast<std::size_t>(x)]);
              const auto h = static_cast<float>(rowHi[static_cast<std::size_t>(x)]);
              lo = l < lo ? l : lo;
              hi = h > hi ? h : hi;
            }
            const std::int64_t block[3] = {mx, my, mz};
            flags_[static_cast<std::size_t>(mx + bx * (my + by * mz))] = lo > hi ? kEmpty : flagsOf(lo, hi, block);
          }
        }
      }
    }
  }

  // Block i's flags, and its leap, at byte i of each (padded: 4-byte
  // gathers stay inside). Apart, so the flags every step reads stay as
  // small as they were (a 256³ brick's fit this CPU's L2).
  const std::uint8_t* flags() const { return flags_.data(); }
  const std::uint8_t* leaps() const { return leaps_.data(); }
  std::uint8_t flagsOf(std::size_t block) const { return flags_[block]; }
  std::uint8_t leapOf(std::size_t block) const { return leaps_[block]; }
  const std::int64_t (&counts() const)[3] { return count_; }

  // The block of local position u, and its flags.
  std::uint8_t flagsAt(const float (&u)[3], std::int64_t (&m)[3]) const {
    for (int a = 0; a < 3; ++a) {
      std::int64_t i = static_cast<std::int64_t>(u[a]);
      if (static_cast<float>(i) > u[a]) --i;
      m[a] = std::clamp<std::int64_t>(i < 0 ? 0 : i / kSize, 0, count_[a] - 1);
    }
    return flags_[index(m)];
  }
  // The block of local position u, and whether it is empty.
  bool emptyAt(const float (&u)[3], std::int64_t (&m)[3]) const { return flagsAt(u, m) & kEmpty; }
  // Pre-integrated views: whether blocks of these flags are empty blocks of one numbered transparent run.
  static bool oneEmptyRun(std::uint8_t f, std::uint8_t g) { return (f & kEmpty) && f == g && (f >> kLevelShift) != 0; }
  // Block m's step level (0 without an error budget).
  int levelOf(const std::int64_t (&m)[3]) const { return flags_[index(m)] >> kLevelShift; }

  // Samples u + j du, j = 0, 1, ..., that surely stay in block m or, for an
  // empty block, in the cube of blocks its leap spans (at least 1).
  std::int64_t stepsInside(const float (&u)[3], const float (&du)[3], const std::int64_t (&m)[3]) const {
    const std::int64_t reach = std::max<std::int64_t>(1, leaps_[index(m)]);
    float steps = std::numeric_limits<float>::infinity();
    for (int a = 0; a < 3; ++a) {
      if (du[a] > 0) steps = std::min(steps, (static_cast<float>((m[a] + reach) * kSize) - u[a]) / du[a]);
      else if (du[a] < 0) steps = std::min(steps, (u[a] - static_cast<float>((m[a] + 1 - reach) * kSize)) / -du[a]);
    }
    return surelyInside(steps);
  }
  // The whole samples before the fractional count `steps` to a face: a
  // margin of a thousandth of a step, and a millionth of the count (the
  // division's rounding over long leaps), keeps float rounding from stepping
  // over a sample beyond the face. The packet kernel computes it alike.
  static std::int64_t surelyInside(float steps) {
    const float margin = 1e-3f + 1e-6f * std::min(steps, 1e9f);
    return std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(std::min(steps, 1e9f) - margin)));
  }

  // How blocks may share a leap: point-sampled and budgeted views, any
  // empty blocks (a skipped sample adds nothing, whatever its block's step
  // level); pre-integrated ones, only blocks of one numbered transparent run
  // (a step between two runs may cross the band between them).
  enum class Leaping { AnyEmpty, SameNumberedRun };
  // Each empty block's leap r: every block within r - 1 blocks of it along
  // each axis (a cube, cut at the grid's faces: no sample lies beyond them)
  // is empty (and, by SameNumberedRun, of its run), for r - 1 in 0, 1, 2,
  // 4, ..., kMaxLeapRadius (at most 2x short of the chessboard distance to
  // the nearest unlike block); 1 for an empty block that may not leap, 0
  // for a block that is not empty. Called once the flags are final.
  static constexpr int kMaxLeapRadius = 128;
  void findLeaps(Leaping rule);

  // Error budgets: each block's level becomes the lowest of its own and its
  // neighbours' (a step taken in one block may end in the next).
  void lowerLevelsToNeighbours() {
    if (std::none_of(flags_.begin(), flags_.end(), [](std::uint8_t f) { return f >> kLevelShift; })) return;
    const std::vector<std::uint8_t> raw = flags_;
    const std::int64_t bx = count_[0], by = count_[1], bz = count_[2];
    for (std::int64_t z = 0; z < bz; ++z)
      for (std::int64_t y = 0; y < by; ++y)
        for (std::int64_t x = 0; x < bx; ++x) {
          int level = raw[static_cast<std::size_t>(x + bx * (y + by * z))] >> kLevelShift;
          for (std::int64_t k = std::max<std::int64_t>(z - 1, 0); k <= std::min(z + 1, bz - 1); ++k)
            for (std::int64_t j = std::max<std::int64_t>(y - 1, 0); j <= std::min(y + 1, by - 1); ++j)
              for (std::int64_t i = std::max<std::int64_t>(x - 1, 0); i <= std::min(x + 1, bx - 1); ++i)
                level = std::min(level, raw[static_cast<std::size_t>(i + bx * (j + by * k))] >> kLevelShift);
          std::uint8_t& f = flags_[static_cast<std::size_t>(x + bx * (y + by * z))];
          f = static_cast<std::uint8_t>((f & kEmpty) | (level << kLevelShift));
        }
  }

 private:
  // lo, hi = the elementwise range of lo, hi and `rows` consecutive rows of
  // n cells: one pass over lo and hi for a block's kSize + 1 rows (a count
  // known at compile time, so the rows unroll inside the vector loop).
  template <class T, class Fold>
  static void foldRows(const T* first, std::int64_t rows, std::int64_t n, Fold* lo, Fold* hi) {
    if (rows == kSize + 1) return foldRowsOf<kSize + 1>(first, n, lo, hi);
    for (std::int64_t r = 0; r < rows; ++r) foldRowsOf<1>(first + r * n, n, lo, hi);
  }
  template <int Rows, class T, class Fold>
  static void foldRowsOf(const T* __restrict first, std::int64_t n, Fold* __restrict lo, Fold* __restrict hi) {
#pragma omp simd
    for (std::int64_t x = 0; x < n; ++x) {
      Fold l = lo[x], h = hi[x];
#pragma GCC unroll 8
      for (int r = 0; r < Rows; ++r) {
        const auto c = static_cast<Fold>(first[r * n + x]);
        l = c < l ? c : l;
        h = c > h ? c : h;
      }
      lo[x] = l, hi[x] = h;
    }
  }

  std::size_t index(const std::int64_t (&m)[3]) const {
    return static_cast<std::size_t>(m[0] + count_[0] * (m[1] + count_[1] * m[2]));
  }

  std::int64_t count_[3];
  std::vector<std::uint8_t> flags_, leaps_;  // per block
};

}  // namespace kiln::render::raycast
