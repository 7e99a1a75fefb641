// SPDX-License-Identifier: Apache-2.0
// Solver files read a brick at a time: staggered variables average to cell
// centres, ghosts repeat the edge, sums and speeds, fill values are NaN;
// CM1 spacing comes from its coordinates.
#include "kiln_test.h"
#include "solver_files.h"

#include <cmath>

#include "kiln/formats/solver_file.h"

namespace kiln::formats {
namespace {

using kiln::testing::TempFolder;
using namespace kiln::testing;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

TEST(SolverFile, StaggeredVariablesAverageToCellCentres) {
  TempFolder tmp;
  const auto file = formats::SolverFile::open(writeWrf(tmp.path()).string());
  const formats::GridDescription g = file->describe("U");
  EXPECT_EQ(g.conventions, "WRF");
  EXPECT_EQ(g.cells, (std::array<std::int64_t, 3>{NX, NY, NZ}));
  EXPECT_EQ(g.spacing, (std::array<double, 3>{500, 500, 500}));
  std::vector<float> cells;
  file->read("U", 0, {4, 0, 0}, {3, 2, 2}, 1, cells);  // cells 3..7 with ghosts
  ASSERT_EQ(cells.size(), 5u * 4u * 4u);
  for (int i = 0; i < 5; ++i) EXPECT_FLOAT_EQ(cells[static_cast<std::size_t>(i + 5 * 5)], 3.5f + static_cast<float>(i));
  file->read("U", 0, {0, 0, 0}, {2, 2, 2}, 1, cells);  // ghosts beyond x = 0 repeat cell 0
  EXPECT_FLOAT_EQ(cells[4 * 4 + 0 + 4], cells[4 * 4 + 1 + 4]);
  EXPECT_FLOAT_EQ(cells[4 * 4 + 1 + 4], 0.5f);
  // speed(U, U) = sqrt(2) U; QCLOUD + U sums; QRAIN's fill is NaN.
  file->read("speed(U,U)", 0, {4, 0, 0}, {1, 1, 1}, 0, cells);
  EXPECT_FLOAT_EQ(cells[0], std::sqrt(2.0f) * 4.5f);
  file->read("QCLOUD+U", 1, {BI, BJ, BK}, {1, 1, 1}, 0, cells);
  EXPECT_FLOAT_EQ(cells[0], 1.0f + static_cast<float>(BI) + 0.5f);
  file->read("QRAIN", 0, {0, 0, 0}, {1, 1, 1}, 0, cells);
  EXPECT_TRUE(std::isnan(cells[0]));
}

TEST(SolverFile, Cm1SpacingComesFromTheCoordinatesAndStretchingIsNoted) {
  TempFolder tmp;
  const formats::GridDescription g = formats::SolverFile::open(writeWrf(tmp.path(), true).string())->describe("qc");
  EXPECT_EQ(g.conventions, "CM1");
  EXPECT_NEAR(g.spacing[0], 500.0, 1e-3);
  EXPECT_THAT(g.notes, ::testing::Contains(HasSubstr("zh is stretched")));
  // No zf in the file: faces midway between the centres, the ends extrapolated.
  ASSERT_EQ(g.faces[2].size(), static_cast<std::size_t>(NZ + 1));
  EXPECT_TRUE(g.faces[0].empty() && g.faces[1].empty());
  for (int k = 1; k < NZ; ++k)
    EXPECT_NEAR(g.faces[2][static_cast<std::size_t>(k)], 0.5 * (cm1CentreHeight(k - 1) + cm1CentreHeight(k)), 1e-2);
  EXPECT_NEAR(g.faces[2][0], cm1CentreHeight(0) - (g.faces[2][1] - cm1CentreHeight(0)), 1e-2);
}

TEST(SolverFile, WrfLevelsAreUsedWhenEveryColumnHasTheSame) {
  TempFolder tmp;
  const auto describe = [&](WrfLevels levels) {
    const fs::path dir = tmp.path() / std::to_string(static_cast<int>(levels));
    fs::create_directories(dir);
    return formats::SolverFile::open(writeWrf(dir, false, levels).string())->describe("QCLOUD");
  };
  const formats::GridDescription flat = describe(WrfLevels::Flat);
  ASSERT_EQ(flat.faces[2].size(), static_cast<std::size_t>(NZ + 1));
  for (int k = 0; k <= NZ; ++k) EXPECT_NEAR(flat.faces[2][static_cast<std::size_t>(k)], levelHeight(k), 0.05);
  EXPECT_THAT(flat.notes, ::testing::Contains(HasSubstr("the same in every column")));
  const formats::GridDescription terrain = describe(WrfLevels::Terrain);
  EXPECT_TRUE(terrain.faces[2].empty());
  EXPECT_THAT(terrain.notes, ::testing::Contains(HasSubstr("differ between columns")));
  EXPECT_THAT(describe(WrfLevels::None).notes, ::testing::Contains(HasSubstr("no PH/PHB")));
}

}  // namespace
}  // namespace kiln::formats
