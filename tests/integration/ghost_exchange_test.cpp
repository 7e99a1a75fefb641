// SPDX-License-Identifier: Apache-2.0
// The ghost exchange under mpirun (1-4 ranks): slab, pencil and block
// decompositions, uneven, of a grid whose every value names its global
// index. Each rank's ghosted array must equal the one brick's array at
// those indices (the neighbours' cells, clamped at the domain's edges),
// for cell and node data, ghost widths 1 and 2, stretched coordinates,
// every cell type; a refused member must not stall the others.
#include <mpi.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fmt/format.h>

#include "kiln/core/error.h"
#include "kiln/insitu/mpi_ghost_exchange.h"
#include "mpi_test_support.h"

namespace kiln::insitu {
namespace {

int rank() { return kiln::testing::worldRank(); }
int ranks() { return kiln::testing::worldSize(); }

constexpr std::array<std::int64_t, 3> kDomain{11, 9, 7};

// The value a grid holds at global index (i, j, k), clamped into the domain.
double valueAt(std::int64_t i, std::int64_t j, std::int64_t k) {
  i = std::clamp<std::int64_t>(i, 0, kDomain[0] - 1);
  j = std::clamp<std::int64_t>(j, 0, kDomain[1] - 1);
  k = std::clamp<std::int64_t>(k, 0, kDomain[2] - 1);
  return static_cast<double>(i + 16 * j + 256 * k);
}
double coordinateAt(int axis, std::int64_t i) { return (axis + 1) * (static_cast<double>(i) + 0.01 * static_cast<double>(i * i)); }

// This rank's box: `axes` of the three axes cut among the ranks, unevenly.
struct Part {
  std::array<std::int64_t, 3> origin{0, 0, 0};
  std::array<int, 3> size{0, 0, 0};
};

Part partOf(int axes, int me, int count) {
  // Split `count` over the first `axes` axes: e.g. 4 ranks, 2 axes -> 2 x 2; 3 ranks, 3 axes -> 3 x 1 x 1.
  std::array<int, 3> split{1, 1, 1};
  int left = count;
  for (int a = 0; a < axes && left > 1; ++a) {
    int f = 2;
    while (left % f != 0) ++f;
    split[a] = (a == axes - 1) ? left : f;
    left /= split[a];
  }
  if (left > 1) split[0] *= left;
  std::array<int, 3> at{me % split[0], (me / split[0]) % split[1], me / (split[0] * split[1])};
  Part p;
  for (int a = 0; a < 3; ++a) {
    // Uneven: the first part takes one more than its share.
    std::vector<std::int64_t> cuts{0};
    for (int c = 1; c < split[a]; ++c) cuts.push_back(kDomain[a] * c / split[a] + (c == 1 ? 1 : 0));
    cuts.push_back(kDomain[a]);
    p.origin[a] = cuts[static_cast<std::size_t>(at[a])];
    p.size[a] = static_cast<int>(cuts[static_cast<std::size_t>(at[a]) + 1] - p.origin[a]);
  }
  return p;
}

struct Case {
  int axes;  // 1 slab, 2 pencil, 3 block
  int width;
  render::Centering centering;
  bool stretched;
  bool doubles;
};

std::string caseName(const ::testing::TestParamInfo<Case>& info) {
  const Case& c = info.param;
  return fmt::format("{}_width{}_{}{}{}", c.axes == 1 ? "slab" : c.axes == 2 ? "pencil" : "block", c.width,
                     c.centering == render::Centering::Cell ? "cells" : "nodes", c.stretched ? "_stretched" : "",
                     c.doubles ? "_doubles" : "_floats");
}

class GhostExchangeUnderMpi : public ::testing::TestWithParam<Case> {};

TEST_P(GhostExchangeUnderMpi, GivesEachRankTheOneBricksCellsAroundIt) {
  const Case& c = GetParam();
  const Part part = partOf(c.axes, rank(), ranks());
  const bool cells = c.centering == render::Centering::Cell;
  std::vector<double> doubles;
  std::vector<float> floats;
  for (int k = 0; k < part.size[2]; ++k)
    for (int j = 0; j < part.size[1]; ++j)
      for (int i = 0; i < part.size[0]; ++i) {
        doubles.push_back(valueAt(part.origin[0] + i, part.origin[1] + j, part.origin[2] + k));
        floats.push_back(static_cast<float>(doubles.back()));
      }
  std::array<std::vector<double>, 3> coordinates;
  static const render::TransferFunction transfer({{0, 1, 1, 1}}, {{0, 1}});
  render::Brick owned;
  owned.id = static_cast<std::uint32_t>(rank());
  owned.size = part.size;
  owned.ghostWidth = 0;
  owned.cellOrigin = part.origin;
  owned.centering = c.centering;
  owned.domainCells = cells ? std::array<std::int64_t, 3>{0, 0, 0} : kDomain;  // cells: found from the union
  if (c.doubles)
    owned.cells = render::Float64Cells{doubles.data(), 0, 1, &transfer};
  else
    owned.cells = render::Float32Cells{floats.data(), 0, 1, &transfer};
  if (c.stretched)
    for (int a : {0, 2}) {
      for (int i = 0; i < part.size[a] + (cells ? 1 : 0); ++i) coordinates[a].push_back(coordinateAt(a, part.origin[a] + i));
      owned.coordinates[a] = coordinates[a].data();
    }

  const auto exchange = mpiGhostExchange(MPI_COMM_WORLD);
  const std::optional<GhostedBrick> g = exchange->exchange(&owned, c.width);
  ASSERT_TRUE(g.has_value());
  const render::Brick& b = g->brick;
  EXPECT_EQ(b.ghostWidth, c.width);
  EXPECT_EQ(b.domainCells, kDomain);
  const auto alloc = b.allocatedSize();
  std::int64_t wrong = 0, n = 0;
  for (std::int64_t k = 0; k < alloc[2]; ++k)
    for (std::int64_t j = 0; j < alloc[1]; ++j)
      for (std::int64_t i = 0; i < alloc[0]; ++i, ++n) {
        const double expected = valueAt(part.origin[0] - c.width + i, part.origin[1] - c.width + j, part.origin[2] - c.width + k);
        const double got = c.doubles ? std::get<render::Float64Cells>(b.cells).values[n]
                                     : std::get<render::Float32Cells>(b.cells).values[n];
        if (got != expected && wrong++ < 5)
          ADD_FAILURE() << fmt::format("rank {}: ghosted cell ({}, {}, {}) is {}, expected {}", rank(), i, j, k, got, expected);
      }
  EXPECT_EQ(wrong, 0);
  for (int a = 0; a < 3; ++a) {
    if (!c.stretched || a == 1) {
      EXPECT_EQ(b.coordinates[a], nullptr);
      continue;
    }
    // Global coordinates inside the domain, the edge spacing beyond it.
    const std::int64_t last = kDomain[a] - (cells ? 0 : 1);
    for (std::int64_t i = 0; i < alloc[a] + (cells ? 1 : 0); ++i) {
      const std::int64_t global = part.origin[a] - c.width + i;
      double expected = coordinateAt(a, std::clamp<std::int64_t>(global, 0, last));
      if (global < 0) expected -= static_cast<double>(-global) * (coordinateAt(a, 1) - coordinateAt(a, 0));
      if (global > last) expected += static_cast<double>(global - last) * (coordinateAt(a, last) - coordinateAt(a, last - 1));
      EXPECT_DOUBLE_EQ(b.coordinates[a][i], expected) << "rank " << rank() << " axis " << a << " index " << i;
    }
  }
  EXPECT_NO_THROW(render::validate(b));
}

std::vector<Case> cases() {
  std::vector<Case> all;
  for (int axes : {1, 2, 3})
    for (int width : {1, 2}) all.push_back({axes, width, render::Centering::Cell, false, false});
  all.push_back({2, 1, render::Centering::Node, false, true});
  all.push_back({3, 1, render::Centering::Node, true, false});
  all.push_back({2, 2, render::Centering::Cell, true, true});
  return all;
}

INSTANTIATE_TEST_SUITE_P(Decompositions, GhostExchangeUnderMpi, ::testing::ValuesIn(cases()), caseName);

TEST(GhostExchangeUnderMpiRefusals, ARefusedMemberTakesPartAndTheOthersGoOn) {
  const Part part = partOf(1, rank(), ranks());
  std::vector<float> floats(static_cast<std::size_t>(part.size[0]) * part.size[1] * part.size[2], 1.0f);
  static const render::TransferFunction transfer({{0, 1, 1, 1}}, {{0, 1}});
  render::Brick owned;
  owned.size = part.size;
  owned.ghostWidth = 0;
  owned.cellOrigin = part.origin;
  owned.cells = render::Float32Cells{floats.data(), 0, 1, &transfer};
  const auto exchange = mpiGhostExchange(MPI_COMM_WORLD);
  const bool refused = rank() == 0;
  const std::optional<GhostedBrick> g = exchange->exchange(refused ? nullptr : &owned, 1);
  EXPECT_EQ(g.has_value(), !refused);
  // Mismatched widths are refused on every rank alike (nobody waits), each
  // naming the rank that differs and both widths.
  if (ranks() > 1) {
    EXPECT_THAT([&] { exchange->exchange(&owned, rank() == 1 ? 2 : 1); },
                ::testing::ThrowsMessage<InvalidArgument>(::testing::StrEq(
                    "ghost exchange: rank 1 has ghost width 2 where rank 0 has 1; expected the same on every rank")));
  }
  // A member's own bad width is refused on that member only, saying why; the
  // others take part without it.
  {
    const auto attempt = [&] { return exchange->exchange(&owned, rank() == 0 ? 0 : 1); };
    if (rank() == 0)
      EXPECT_THAT(attempt, ::testing::ThrowsMessage<InvalidArgument>(
                               ::testing::HasSubstr(fmt::format("ghost exchange of width 0; expected 1..{}",
                                                                render::kMaxGhostWidth))));
    else
      EXPECT_TRUE(attempt().has_value());
  }
  // And the exchange still works afterwards.
  EXPECT_TRUE(exchange->exchange(&owned, 1).has_value());
}

}  // namespace
}  // namespace kiln::insitu

int main(int argc, char** argv) { return kiln::testing::runMpiTests(argc, argv); }
