// SPDX-License-Identifier: Apache-2.0
// Empty-space blocks: each block's value range is the range of exactly the
// cells trilinear reads in it (its kSize + 1 cells per axis, fewer at the
// far faces), NaN cells ignored and an all-NaN block empty, for float and
// 1-byte cells, sizes that are not multiples of the block and axes one cell
// thick. Checked against a brute-force range computed here.
#include "kiln_test.h"

#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <tuple>
#include <vector>

#include "plugins/raycast/macrocells.h"

namespace kiln::render::raycast {
namespace {

using Range = std::pair<float, float>;
using BlockIndex = std::tuple<std::int64_t, std::int64_t, std::int64_t>;

template <class T>
std::map<BlockIndex, Range> bruteForceRanges(const std::vector<T>& cells, const std::array<std::int64_t, 3>& n,
                                             const std::int64_t (&blocks)[3]) {
  std::map<BlockIndex, Range> out;
  constexpr int k = MacrocellGrid::kSize;
  for (std::int64_t bz = 0; bz < blocks[2]; ++bz)
    for (std::int64_t by = 0; by < blocks[1]; ++by)
      for (std::int64_t bx = 0; bx < blocks[0]; ++bx) {
        float lo = std::numeric_limits<float>::infinity(), hi = -lo;
        for (std::int64_t z = bz * k; z <= std::min(bz * k + k, n[2] - 1); ++z)
          for (std::int64_t y = by * k; y <= std::min(by * k + k, n[1] - 1); ++y)
            for (std::int64_t x = bx * k; x <= std::min(bx * k + k, n[0] - 1); ++x) {
              const float c = static_cast<float>(cells[static_cast<std::size_t>(x + n[0] * (y + n[1] * z))]);
              if (std::isnan(c)) continue;
              lo = std::min(lo, c), hi = std::max(hi, c);
            }
        out[{bx, by, bz}] = {lo, hi};
      }
  return out;
}

template <class T>
void expectBruteForceRanges(const std::vector<T>& cells, const std::array<std::int64_t, 3>& n) {
  std::map<BlockIndex, Range> seen;
  const MacrocellGrid grid(cells.data(), n, [&](float lo, float hi, const std::int64_t (&block)[3]) {
#pragma omp critical
    seen[{block[0], block[1], block[2]}] = {lo, hi};
    return std::uint8_t{0};
  });
  const auto& blocks = grid.counts();
  // An axis one cell thick (a slab) still has one block.
  for (int a = 0; a < 3; ++a)
    EXPECT_EQ(blocks[a], std::max<std::int64_t>(1, (n[a] - 1 + MacrocellGrid::kSize - 1) / MacrocellGrid::kSize));
  const auto expected = bruteForceRanges(cells, n, blocks);
  for (const auto& [block, range] : expected) {
    const auto [bx, by, bz] = block;
    const std::size_t flag = static_cast<std::size_t>(bx + blocks[0] * (by + blocks[1] * bz));
    if (range.first > range.second) {  // nothing but NaN: empty, never classified
      EXPECT_EQ(grid.flags()[flag], MacrocellGrid::kEmpty) << "block " << bx << "," << by << "," << bz;
      EXPECT_FALSE(seen.count(block));
      continue;
    }
    ASSERT_TRUE(seen.count(block)) << "block " << bx << "," << by << "," << bz << " never classified";
    EXPECT_EQ(seen.at(block), range) << "block " << bx << "," << by << "," << bz;
    EXPECT_EQ(grid.flags()[flag], 0);
  }
  EXPECT_EQ(seen.size() + std::count_if(expected.begin(), expected.end(),
                                        [](const auto& e) { return e.second.first > e.second.second; }),
            expected.size());
}

TEST(Macrocells, EachBlocksRangeIsTheRangeOfTheCellsTrilinearReadsInIt) {
  std::mt19937 random(7);
  std::uniform_real_distribution<float> value(-3, 5);
  for (const std::array<std::int64_t, 3> n : {std::array<std::int64_t, 3>{13, 9, 10}, {5, 5, 5}, {23, 6, 17}, {2, 2, 2},
                                             {7, 1, 9}, {1, 1, 6}}) {
    std::vector<float> floats(static_cast<std::size_t>(n[0] * n[1] * n[2]));
    for (float& c : floats) c = value(random);
    // Missing cells here and there, and one block's every cell.
    for (std::size_t i = 3; i < floats.size(); i += 11) floats[i] = std::numeric_limits<float>::quiet_NaN();
    if (n[0] > 8 && n[1] > 8 && n[2] > 8)
      for (int z = 4; z <= 8; ++z)
        for (int y = 4; y <= 8; ++y)
          for (int x = 4; x <= 8; ++x)
            floats[static_cast<std::size_t>(x + n[0] * (y + n[1] * z))] = std::numeric_limits<float>::quiet_NaN();
    SCOPED_TRACE(::testing::Message() << n[0] << "x" << n[1] << "x" << n[2]);
    expectBruteForceRanges(floats, n);
    std::vector<std::uint8_t> bytes(floats.size());
    for (std::uint8_t& c : bytes) c = static_cast<std::uint8_t>(random() % 256);
    expectBruteForceRanges(bytes, n);
  }
}

}  // namespace
}  // namespace kiln::render::raycast
