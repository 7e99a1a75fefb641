// SPDX-License-Identifier: Apache-2.0
// Decompositions cover every cell of the grid exactly once.
#include "kiln_test.h"

#include "kiln/core/error.h"
#include "kiln/scenes/decomposition.h"

namespace kiln::scenes {
namespace {

using ::testing::HasSubstr;

TEST(Decomposition, UnevenSplitCoversEveryCellOnce) {
  const int n = 13;
  const auto bricks = decompose({evenCuts(n, 3), evenCuts(n, 2), evenCuts(n, 5)});
  ASSERT_EQ(bricks.size(), 30u);
  std::vector<int> owners(n * n * n, 0);
  for (const BrickExtent& b : bricks)
    for (int k = 0; k < b.size[2]; ++k)
      for (int j = 0; j < b.size[1]; ++j)
        for (int i = 0; i < b.size[0]; ++i)
          ++owners[static_cast<std::size_t>((b.origin[0] + i) + n * ((b.origin[1] + j) + n * (b.origin[2] + k)))];
  for (int o : owners) EXPECT_EQ(o, 1);
  EXPECT_EQ(evenCuts(13, 3), (std::vector<std::int64_t>{0, 4, 8, 13}));
}

TEST(Decomposition, ParsesAndRejectsBrickCounts) {
  EXPECT_EQ(parseBrickCounts("2x3x4"), (std::array<int, 3>{2, 3, 4}));
  for (const char* bad : {"2x3", "2x3x0", "axbxc", "2x3x4x", "2,3,4"})
    KILN_EXPECT_THROW_WITH(parseBrickCounts(bad), InvalidArgument, HasSubstr(bad), HasSubstr("NXxNYxNZ"));
  KILN_EXPECT_THROW_WITH(evenCuts(4, 5), InvalidArgument, HasSubstr("5 parts of 4 cells"));
  KILN_EXPECT_THROW_WITH(decompose({{{0, 4, 4}, {0, 4}, {0, 4}}}), InvalidArgument, HasSubstr("ascending"));
}

}  // namespace
}  // namespace kiln::scenes
