// SPDX-License-Identifier: Apache-2.0
// Team sessions through the C API, under mpirun: a refusal on one rank is
// every rank's (kiln_open_team agrees before refusing), and a render call
// refused on one member still takes part in the team's ghost exchange and
// is named in the file, so no member waits for it.
#include <mpi.h>

#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "kiln.h"
#include "kiln/formats/dump_folder.h"
#include "kiln/formats/dump_reader.h"
#include "mpi_test_support.h"

namespace {

using ::testing::HasSubstr;

using kiln::testing::SharedTempFolder;

int rank() { return kiln::testing::worldRank(); }
int ranks() { return kiln::testing::worldSize(); }

int64_t world() { return MPI_Comm_c2f(MPI_COMM_WORLD); }

TEST(CApiTeam, OneRanksBadArgumentIsEveryRanksRefusal) {
  SharedTempFolder root;
  kiln_session* s = nullptr;
  const int32_t threads = rank() == 0 ? -1 : 1;
  EXPECT_EQ(kiln_open_team(&s, root.path().c_str(), world(), ranks(), threads), KILN_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(s, nullptr);
  EXPECT_THAT(kiln_last_error(), HasSubstr(rank() == 0 ? "threads -1; expected >= 0" : "another rank"));
  EXPECT_EQ(kiln_open_team(&s, root.path().c_str(), world(), 0, 1), KILN_ERROR_INVALID_ARGUMENT);
  EXPECT_THAT(kiln_last_error(), HasSubstr("team size 0; expected >= 1"));
  // A NULL folder on one rank is voted on like any other refusal.
  EXPECT_EQ(kiln_open_team(&s, rank() == 0 ? nullptr : root.path().c_str(), world(), ranks(), 1),
            KILN_ERROR_INVALID_ARGUMENT);
  EXPECT_THAT(kiln_last_error(), HasSubstr(rank() == 0 ? "must not be NULL" : "another rank"));
}

// Slabs along x, 8 cells each, owned cells only (the ghosts come over MPI).
TEST(CApiTeam, ARenderRefusedOnOneMemberTakesPartInTheExchangeAndIsNamed) {
  SharedTempFolder root;
  kiln_session* s = nullptr;
  ASSERT_EQ(kiln_open_team(&s, root.path().c_str(), world(), ranks(), 1), KILN_OK) << kiln_last_error();
  ASSERT_EQ(kiln_begin_dump(s, 0), KILN_OK);
  kiln_view v;
  kiln_view_defaults(&v);
  v.width = 16, v.height = 12;
  v.eye[0] = 0.5 * ranks(), v.eye[1] = -3, v.eye[2] = 0.5;
  v.look_at[0] = 0.5 * ranks(), v.look_at[1] = 0.5, v.look_at[2] = 0.5;
  v.step = 1.0 / 16, v.opacity_unit_length = 1.0 / 8;
  kiln_brick b;
  kiln_brick_defaults(&b);
  b.id = static_cast<uint32_t>(rank());
  for (int a = 0; a < 3; ++a) b.size[a] = 8, b.cell_size[a] = 1.0 / 8, b.domain_size[a] = 8;
  b.domain_size[0] = 8 * ranks();
  b.cell_origin[0] = 8 * rank();
  b.ghost_exchange = 1;
  const std::vector<float> cells(8 * 8 * 8, 0.5f);
  const float points[10] = {0, 1, 1, 1, 0.2f, 1, 1, 1, 1, 0.2f};
  // Rank 0 hands over no cells: refused, but it meets the others in the exchange.
  const kiln_status status = kiln_render_f32(s, &v, &b, rank() == 0 ? nullptr : cells.data(), 0, 1, 2, points);
  if (rank() == 0) {
    EXPECT_EQ(status, KILN_ERROR_INVALID_ARGUMENT);
    EXPECT_THAT(kiln_last_error(), HasSubstr("cells is NULL"));
  } else {
    EXPECT_EQ(status, KILN_OK) << kiln_last_error();
  }
  EXPECT_NE(kiln_end_dump(s), KILN_OK);  // the team's file names its loss
  EXPECT_THAT(kiln_last_error(), HasSubstr("cells is NULL"));
  EXPECT_EQ(kiln_close(s), KILN_OK) << kiln_last_error();
  MPI_Barrier(MPI_COMM_WORLD);
  if (rank() == 0) {
    const auto files = kiln::formats::listDumpFiles(root.path(), 0);
    ASSERT_EQ(files.size(), 1u);
    const kiln::formats::DumpReader reader(files[0]);
    ASSERT_TRUE(reader.team().has_value());
    ASSERT_EQ(reader.team()->missing.size(), 1u);
    EXPECT_EQ(reader.team()->missing[0].member, 0u);
    EXPECT_THAT(reader.team()->missing[0].reason, HasSubstr("cells is NULL"));
  }
}

}  // namespace

int main(int argc, char** argv) { return kiln::testing::runMpiTests(argc, argv); }
