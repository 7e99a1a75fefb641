// SPDX-License-Identifier: Apache-2.0
// Empty-space blocks: each block's value range is the range of exactly the
// cells trilinear reads in it (its kSize + 1 cells per axis, fewer at the
// far faces), NaN cells ignored and an all-NaN block empty, for float and
// 1-byte cells, sizes that are not multiples of the block and axes one cell
// thick. Checked against a brute-force range computed here. Each empty
// block's leap (the cube of blocks like it around it, its radius doubling)
// is checked against a brute-force chessboard distance.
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
      EXPECT_EQ(grid.flagsOf(flag), MacrocellGrid::kEmpty) << "block " << bx << "," << by << "," << bz;
      EXPECT_FALSE(seen.count(block));
      continue;
    }
    ASSERT_TRUE(seen.count(block)) << "block " << bx << "," << by << "," << bz << " never classified";
    EXPECT_EQ(seen.at(block), range) << "block " << bx << "," << by << "," << bz;
    EXPECT_EQ(grid.flagsOf(flag), 0);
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

// Blocks of a few kinds in boxes: not empty, empty in run 1 or 2, empty unnumbered (run 0).
std::vector<std::uint8_t> boxesOfFlags(const std::int64_t (&blocks)[3], std::mt19937& random) {
  const std::uint8_t kinds[] = {0, MacrocellGrid::kEmpty | 1 << MacrocellGrid::kLevelShift,
                                MacrocellGrid::kEmpty | 2 << MacrocellGrid::kLevelShift, MacrocellGrid::kEmpty};
  std::vector<std::uint8_t> flags(static_cast<std::size_t>(blocks[0] * blocks[1] * blocks[2]), kinds[1]);
  // One box of every kind at least 3 blocks wide first (where the grid has room), then any.
  for (int box = 0; box < 10; ++box) {
    std::int64_t lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = static_cast<std::int64_t>(random() % static_cast<std::uint32_t>(blocks[a]));
      hi[a] = std::min<std::int64_t>(blocks[a], lo[a] + (box < 4 ? 3 : 1) + static_cast<std::int64_t>(random() % 4));
    }
    const std::uint8_t kind = kinds[box < 4 ? box : random() % 4];
    for (std::int64_t z = lo[2]; z < hi[2]; ++z)
      for (std::int64_t y = lo[1]; y < hi[1]; ++y)
        for (std::int64_t x = lo[0]; x < hi[0]; ++x) flags[static_cast<std::size_t>(x + blocks[0] * (y + blocks[1] * z))] = kind;
  }
  return flags;
}

TEST(Macrocells, EachEmptyBlocksLeapIsTheLargestAlikeCubeOfADoublingRadius) {
  std::mt19937 random(11);
  for (const std::array<std::int64_t, 3> n : {std::array<std::int64_t, 3>{61, 45, 37}, {21, 9, 33}, {2, 2, 2}, {7, 1, 9}}) {
    for (const auto rule : {MacrocellGrid::Leaping::AnyEmpty, MacrocellGrid::Leaping::SameNumberedRun}) {
      std::int64_t blocks[3];
      for (int a = 0; a < 3; ++a) blocks[a] = std::max<std::int64_t>(1, (n[a] - 1 + MacrocellGrid::kSize - 1) / MacrocellGrid::kSize);
      const std::vector<std::uint8_t> flags = boxesOfFlags(blocks, random);
      const std::vector<float> cells(static_cast<std::size_t>(n[0] * n[1] * n[2]), 0.0f);
      MacrocellGrid grid(cells.data(), n, [&](float, float, const std::int64_t (&b)[3]) {
        return flags[static_cast<std::size_t>(b[0] + blocks[0] * (b[1] + blocks[1] * b[2]))];
      });
      grid.findLeaps(rule);
      const auto leaps = [&](std::uint8_t f) {
        return (f & MacrocellGrid::kEmpty) && (rule == MacrocellGrid::Leaping::AnyEmpty || f >> MacrocellGrid::kLevelShift);
      };
      int longest = 0;
      for (std::int64_t z = 0; z < blocks[2]; ++z)
        for (std::int64_t y = 0; y < blocks[1]; ++y)
          for (std::int64_t x = 0; x < blocks[0]; ++x) {
            const auto i = static_cast<std::size_t>(x + blocks[0] * (y + blocks[1] * z));
            int expected = !(flags[i] & MacrocellGrid::kEmpty) ? 0 : 1;
            if (leaps(flags[i])) {
              int distance = std::numeric_limits<int>::max();  // to the nearest unlike block
              for (std::int64_t k = 0; k < blocks[2]; ++k)
                for (std::int64_t j = 0; j < blocks[1]; ++j)
                  for (std::int64_t m = 0; m < blocks[0]; ++m) {
                    const auto c = static_cast<std::size_t>(m + blocks[0] * (j + blocks[1] * k));
                    const bool alike = rule == MacrocellGrid::Leaping::AnyEmpty ? (flags[c] & MacrocellGrid::kEmpty) != 0
                                                                                : flags[c] == flags[i];
                    if (alike && leaps(flags[c])) continue;
                    const auto d = std::max({std::abs(m - x), std::abs(j - y), std::abs(k - z)});
                    distance = std::min<int>(distance, static_cast<int>(d));
                  }
              // The cube's radius doubles (0, 1, 2, 4, ...) while it fits, and past the widest axis stops.
              const auto widest = static_cast<int>(std::max({blocks[0], blocks[1], blocks[2]}));
              int radius = 0;
              for (;;) {
                const int next = radius + std::max(radius, 1);
                if (radius >= std::min(MacrocellGrid::kMaxLeapRadius, widest) || next > distance - 1) break;
                radius = next;
              }
              expected = radius + 1;
            }
            ASSERT_EQ(grid.leapOf(i), expected) << n[0] << "x" << n[1] << "x" << n[2] << " block " << x << "," << y << "," << z;
            ASSERT_EQ(grid.flagsOf(i), flags[i]);
            longest = std::max(longest, expected);
          }
      if (n[0] > 40) {
        EXPECT_GE(longest, 3) << "the boxes leave room for long leaps";
      }
    }
  }
}

// A row of 258 blocks, the first not empty: leaps grow with the distance
// from it through every round of the doubling, up to the cap of 129.
TEST(Macrocells, LeapsAlongALongEmptyRowReachTheirCap) {
  const std::array<std::int64_t, 3> n{1030, 2, 2};
  const std::vector<float> cells(static_cast<std::size_t>(n[0] * n[1] * n[2]), 0.0f);
  const std::uint8_t empty = MacrocellGrid::kEmpty | 1 << MacrocellGrid::kLevelShift;
  MacrocellGrid grid(cells.data(), n, [&](float, float, const std::int64_t (&b)[3]) {
    return b[0] == 0 ? std::uint8_t{0} : empty;
  });
  ASSERT_EQ(grid.counts()[0], 258);
  grid.findLeaps(MacrocellGrid::Leaping::AnyEmpty);
  EXPECT_EQ(grid.leapOf(0), 0);
  // Block i lies i blocks from the unlike one: a cube of radius R fits where R <= i - 1.
  const std::pair<int, int> expected[] = {{1, 1}, {2, 2}, {3, 3}, {4, 3}, {5, 5}, {8, 5}, {9, 9}, {16, 9}, {17, 17},
                                          {33, 33}, {64, 33}, {65, 65}, {128, 65}, {129, 129}, {200, 129}, {257, 129}};
  for (const auto& [block, leap] : expected) EXPECT_EQ(grid.leapOf(static_cast<std::size_t>(block)), leap) << "block " << block;
}

}  // namespace
}  // namespace kiln::render::raycast
