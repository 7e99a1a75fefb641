// SPDX-License-Identifier: Apache-2.0
// Team dump writers under MPI, run by ctest at 1, 3 and 4 ranks: teams of
// 1, 2 and 3 ranks (odd counts leave a short last team) and a team
// communicator supplied by the solver. Every rank's partial lands exactly
// once, in its team's file, and the files say how many teams there are.
#include <mpi.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include <fmt/format.h>

#include "kiln/formats/dump.h"
#include "kiln/formats/team_writer.h"
#include "mpi_test_support.h"

namespace kiln::formats {
namespace {

using kiln::testing::SharedTempFolder;
using kiln::testing::worldRank;
using kiln::testing::worldSize;

DumpContents stepOfRank(std::uint64_t dump) {
  DumpContents c;
  c.header.dumpNumber = dump;
  View v;
  v.id = 3;
  v.width = 24;
  v.height = 8;
  v.precision = PixelPrecision::F32;
  c.views = {v};
  PartialPlane p;
  p.viewId = 3;
  p.brickId = static_cast<std::uint32_t>(worldRank());
  p.rect = {worldRank() % 24, 0, worldRank() % 24 + 1, 8};
  for (int i = 0; i < 8; ++i) p.pixels.push_back({0.0f, 0.0f, 0.0f, static_cast<float>(worldRank() + 1) / 64.0f});
  c.partials = {p};
  return c;
}

void expectEveryRankOnce(const std::filesystem::path& root, std::uint64_t dump, int teams) {
  MPI_Barrier(MPI_COMM_WORLD);
  if (worldRank() != 0) return;
  const auto files = listDumpFiles(root, dump);
  ASSERT_EQ(static_cast<int>(files.size()), teams);
  std::vector<int> seen(static_cast<std::size_t>(worldSize()), 0);
  for (const auto& f : files) {
    const DumpContents c = readDumpFile(f);
    EXPECT_EQ(static_cast<int>(c.header.writerCount), teams);
    ASSERT_EQ(c.views.size(), 1u);
    for (const PartialPlane& p : c.partials) {
      ASSERT_LT(p.brickId, seen.size());
      ++seen[p.brickId];
      EXPECT_EQ(p.pixels[0].a, static_cast<float>(p.brickId + 1) / 64.0f);
    }
  }
  for (int r = 0; r < worldSize(); ++r) EXPECT_EQ(seen[static_cast<std::size_t>(r)], 1) << "rank " << r;
}

TEST(TeamDumpWriter, TeamsOfEverySizeWriteEveryRankOnce) {
  const SharedTempFolder folder;
  const std::filesystem::path& root = folder.path();
  for (int teamSize : {1, 2, 3}) {
    DumpWriterOptions o;
    o.root = root / fmt::format("teams{}", teamSize);
    TeamDumpWriter writer(MPI_COMM_WORLD, teamSize, o);
    const int expectedTeams = (worldSize() + teamSize - 1) / teamSize;
    EXPECT_EQ(writer.teamCount(), expectedTeams);
    EXPECT_EQ(writer.teamIndex(), worldRank() / teamSize);
    for (std::uint64_t d = 0; d < 3; ++d) EXPECT_TRUE(writer.submit(stepOfRank(d)).ok());
    EXPECT_TRUE(writer.close().ok());
    for (std::uint64_t d = 0; d < 3; ++d) expectEveryRankOnce(o.root, d, expectedTeams);
  }
}

TEST(TeamDumpWriter, SolverSuppliedTeamCommunicator) {
  const SharedTempFolder folder;
  const std::filesystem::path& root = folder.path();
  // Even and odd ranks form two teams, not consecutive ones.
  MPI_Comm team;
  MPI_Comm_split(MPI_COMM_WORLD, worldRank() % 2, worldRank(), &team);
  DumpWriterOptions o;
  o.root = root;
  TeamDumpWriter writer(MPI_COMM_WORLD, team, o);
  MPI_Comm_free(&team);
  EXPECT_EQ(writer.teamCount(), std::min(worldSize(), 2));
  EXPECT_TRUE(writer.submit(stepOfRank(7)).ok());
  EXPECT_TRUE(writer.close().ok());
  expectEveryRankOnce(root, 7, std::min(worldSize(), 2));
}

TEST(TeamDumpWriter, WriteFailureReachesEveryMember) {
  DumpWriterOptions o;
  o.root = "/proc/kiln-cannot-write-here";
  o.log = [](const std::string&) {};
  TeamDumpWriter writer(MPI_COMM_WORLD, 2, o);
  EXPECT_TRUE(writer.submit(stepOfRank(1)).ok());
  const WriteStatus s = writer.flush();
  EXPECT_NE(s.error.find("not written"), std::string::npos) << s.error;
}

// A member that cannot make its step (its render failed, or it skipped the
// begin) still meets the team in the gather: the file names it and why,
// every member hears of it, and the other members' partials are kept.
TEST(TeamDumpWriter, AMemberThatFailsIsNamedInTheFileAndReachesEveryMember) {
  if (worldSize() < 2) GTEST_SKIP() << "needs a team of two";
  const SharedTempFolder folder;
  const std::filesystem::path& root = folder.path();
  DumpWriterOptions o;
  o.root = root;
  o.log = [](const std::string&) {};
  TeamDumpWriter writer(MPI_COMM_WORLD, worldSize(), o);  // one team of every rank
  const WriteStatus s = worldRank() == 1 ? writer.submitFailure(4, "rank 1's render failed") : writer.submit(stepOfRank(4));
  EXPECT_THAT(s.error, ::testing::HasSubstr("member 1: rank 1's render failed")) << "rank " << worldRank();
  EXPECT_TRUE(writer.close().ok());
  MPI_Barrier(MPI_COMM_WORLD);
  if (worldRank() == 0) {
    const DumpContents c = readDumpFile(dumpFilePath(root, 4, 0));
    ASSERT_TRUE(c.team);
    EXPECT_EQ(c.team->members, static_cast<std::uint32_t>(worldSize()));
    ASSERT_EQ(c.team->missing.size(), 1u);
    EXPECT_EQ(c.team->missing[0].member, 1u);
    EXPECT_FALSE(c.team->missing[0].view) << "every view of the member is missing";
    EXPECT_EQ(c.partials.size(), static_cast<std::size_t>(worldSize() - 1));
    for (const PartialPlane& p : c.partials) EXPECT_NE(p.brickId, 1u);
  }
}

// KILN_FAULT=team-encode@1 (set by ctest for this run) makes rank 1's encode
// throw: it still takes part, and the file names it. The ctest run fails on
// a skip, so a run where the fault is not set cannot pass.
TEST(TeamDumpWriter, InjectedEncodeFailureIsNamedAndNeverHangs) {
  const char* fault = std::getenv("KILN_FAULT");
  if (!fault) GTEST_SKIP() << "run with KILN_FAULT=team-encode@1";
  ASSERT_STREQ(fault, "team-encode@1") << "this case expects exactly rank 1's encode to fail";
  if (worldSize() < 2) GTEST_SKIP() << "needs a team of two";
  const SharedTempFolder folder;
  const std::filesystem::path& root = folder.path();
  DumpWriterOptions o;
  o.root = root;
  o.log = [](const std::string&) {};
  TeamDumpWriter writer(MPI_COMM_WORLD, 2, o);
  const WriteStatus s = writer.submit(stepOfRank(9));
  if (worldRank() < 2) EXPECT_THAT(s.error, ::testing::HasSubstr("member 1: injected fault")) << "rank " << worldRank();
  else EXPECT_TRUE(s.ok()) << s.error;
  EXPECT_TRUE(writer.close().ok());
  MPI_Barrier(MPI_COMM_WORLD);
  if (worldRank() == 0) {
    const DumpContents c = readDumpFile(dumpFilePath(root, 9, 0));
    ASSERT_TRUE(c.team);
    EXPECT_EQ(c.team->members, 2u);
    ASSERT_EQ(c.team->missing.size(), 1u);
    EXPECT_EQ(c.team->missing[0].member, 1u);
    EXPECT_FALSE(c.team->missing[0].view) << "every view of the member is missing";
    EXPECT_EQ(c.team->missing[0].reason, "injected fault (KILN_FAULT=team-encode@1)");
    // Member 0's partial is kept; member 1 (rank 1) has none in the file.
    ASSERT_EQ(c.partials.size(), 1u);
    EXPECT_EQ(c.partials[0].brickId, 0u);
    EXPECT_EQ(c.partials[0].pixels[0].a, 1.0f / 64.0f);
    // The other teams met no fault: their files are complete.
    const int teams = (worldSize() + 1) / 2;
    ASSERT_EQ(static_cast<int>(listDumpFiles(root, 9).size()), teams);
    for (int t = 1; t < teams; ++t) {
      const DumpContents other = readDumpFile(dumpFilePath(root, 9, static_cast<std::uint32_t>(t)));
      ASSERT_TRUE(other.team) << "team " << t;
      EXPECT_TRUE(other.team->complete()) << "team " << t;
    }
  }
}

}  // namespace
}  // namespace kiln::formats

int main(int argc, char** argv) { return kiln::testing::runMpiTests(argc, argv); }
