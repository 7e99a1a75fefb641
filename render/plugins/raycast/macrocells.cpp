// SPDX-License-Identifier: Apache-2.0
#include "plugins/raycast/macrocells.h"

#include <algorithm>
#include <memory>

namespace kiln::render::raycast {
namespace {

// out = op(in[-s], in, in[+s]) along one axis, the neighbours clamped
// into the grid: in vectors along x where the row is whole, and across
// the lines of y and z (the rows of a plane, the planes of the grid).
template <class Op>
void filterAxis(const std::uint8_t* in, std::uint8_t* out, const std::int64_t (&count)[3], int axis, std::int64_t s,
                Op op) {
  const std::int64_t total = count[0] * count[1] * count[2];
  if (axis == 0) {
    const std::int64_t n = count[0];
    for (std::int64_t row = 0; row < total; row += n) {
      const std::uint8_t* __restrict r = in + row;
      std::uint8_t* __restrict o = out + row;
      const auto at = [&](std::int64_t x) { return op(r[std::max<std::int64_t>(x - s, 0)], r[x], r[std::min(x + s, n - 1)]); };
      const std::int64_t inner0 = std::min(s, n), inner1 = std::max(inner0, n - s);
      for (std::int64_t x = 0; x < inner0; ++x) o[x] = at(x);
#pragma omp simd
      for (std::int64_t x = inner0; x < inner1; ++x) o[x] = op(r[x - s], r[x], r[x + s]);
      for (std::int64_t x = inner1; x < n; ++x) o[x] = at(x);
    }
    return;
  }
  const std::int64_t line = axis == 1 ? count[0] : count[0] * count[1];  // elements between neighbours
  const std::int64_t n = count[axis];
  for (std::int64_t slab = 0; slab < total; slab += n * line) {
    for (std::int64_t k = 0; k < n; ++k) {
      const std::uint8_t* __restrict below = in + slab + std::max<std::int64_t>(k - s, 0) * line;
      const std::uint8_t* __restrict at = in + slab + k * line;
      const std::uint8_t* __restrict above = in + slab + std::min(k + s, n - 1) * line;
      std::uint8_t* __restrict o = out + slab + k * line;
#pragma omp simd
      for (std::int64_t j = 0; j < line; ++j) o[j] = op(below[j], at[j], above[j]);
    }
  }
}

}  // namespace

void MacrocellGrid::findLeaps(Leaping rule) {
  // Each block's key: kEmpty where any empty block is alike (AnyEmpty),
  // its flags where only its run is (always odd: kEmpty is set), else 0.
  // An erosion keeps a key where the blocks s away on both sides along an
  // axis hold the same key, else gives 0; three of them (x, y, z) turn "the
  // cube of radius R around each block is alike" into radius R + s, so the
  // radius doubles each round (1, 2, 4, ...), the windows cut at the grid's
  // faces (nothing lies beyond them). A leap is 1 + the largest such R that
  // fits: at most 2x short of the chessboard distance to the nearest unlike
  // block, never past it.
  const auto total = static_cast<std::size_t>(count_[0] * count_[1] * count_[2]);
  const auto buffers = std::make_unique_for_overwrite<std::uint8_t[]>(3 * total);
  std::uint8_t *key = buffers.get(), *scratch = key + total, *reach = scratch + total;
  const std::uint8_t numbered = rule == Leaping::SameNumberedRun ? static_cast<std::uint8_t>(0xff << kLevelShift) : 0;
  std::uint8_t anyLeaps = 0;
#pragma omp simd reduction(| : anyLeaps)
  for (std::size_t i = 0; i < total; ++i) {
    const std::uint8_t f = flags_[i];
    const bool leaps = (f & kEmpty) && (numbered == 0 || (f & numbered) != 0);
    key[i] = !leaps ? 0 : numbered == 0 ? kEmpty : f;
    reach[i] = f & kEmpty;
    anyLeaps |= leaps;
  }
  const auto alike = [](std::uint8_t before, std::uint8_t at, std::uint8_t after) {
    return before == at && after == at ? at : std::uint8_t{0};
  };
  // Past the grid's widest axis a cube covers it all.
  const std::int64_t widest = std::max({count_[0], count_[1], count_[2]});
  for (std::int64_t radius = 0; anyLeaps && radius < std::min<std::int64_t>(kMaxLeapRadius, widest);) {
    const std::int64_t s = std::max<std::int64_t>(radius, 1);
    for (int axis = 0; axis < 3; ++axis) {
      filterAxis(key, scratch, count_, axis, s, alike);
      std::swap(key, scratch);
    }
    radius += s;
    const auto leap = static_cast<std::uint8_t>(radius + 1);
    anyLeaps = 0;
#pragma omp simd reduction(| : anyLeaps)
    for (std::size_t i = 0; i < total; ++i) {
      reach[i] = key[i] != 0 ? leap : reach[i];
      anyLeaps |= key[i];
    }
  }
  std::copy_n(reach, total, leaps_.begin());
}

}  // namespace kiln::render::raycast
