// SPDX-License-Identifier: Apache-2.0
// The tool's MPI session under mpirun: every rank's lines reach rank 0 whole
// and in rank order (a failure message may hold newlines and colons), and
// the finish summaries add up.
#include <mpi.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fmt/format.h>

#include "kiln/jobs/mpi_session.h"
#include "kiln/jobs/shares.h"
#include "mpi_test_support.h"

namespace kiln::jobs {
namespace {

using kiln::testing::worldRank;
using kiln::testing::worldSize;

// Rank r's lines: a two-line message, an empty line, one with colons and
// digits where a length would be; rank 1 has none.
std::vector<std::string> linesOf(int rank) {
  if (rank == 1) return {};
  return {fmt::format("rank {}: dump 7 failed:\n  partial 3: checksum", rank), "", fmt::format("12:{}:", rank)};
}

TEST(MpiSession, LinesReachTheRootWholeAndInRankOrder) {
  const MpiSession mpi;
  ASSERT_TRUE(mpi.active());
  ASSERT_EQ(mpi.size(), worldSize());
  const std::vector<std::string> all = mpi.gatherLinesToRoot(linesOf(worldRank()));
  if (worldRank() != 0) return;
  std::vector<std::string> expected;
  for (int r = 0; r < worldSize(); ++r)
    for (const std::string& line : linesOf(r)) expected.push_back(line);
  EXPECT_EQ(all, expected);
}

TEST(MpiSession, FinishSummariesAddUpOnTheRoot) {
  const MpiSession mpi;
  finish::FinishSummary mine;
  mine.itemsFinished = worldRank() + 1;
  mine.failures = {fmt::format("rank {}\nfailed", worldRank())};
  const finish::FinishSummary all = reduceSummary(mine, mpi);
  if (worldRank() != 0) return;
  const int n = worldSize();
  EXPECT_EQ(all.itemsFinished, n * (n + 1) / 2);
  ASSERT_EQ(all.failures.size(), static_cast<std::size_t>(n));
  EXPECT_EQ(all.failures.back(), fmt::format("rank {}\nfailed", worldSize() - 1));
}

}  // namespace
}  // namespace kiln::jobs

int main(int argc, char** argv) { return kiln::testing::runMpiTests(argc, argv); }
