// SPDX-License-Identifier: Apache-2.0
// Image names are built and read back by the same rules: every name a
// pattern makes parses back to its view, dump and layer; other names
// (latest images, other views' layers, temporaries) do not.
#include "kiln_test.h"

#include "kiln/core/output_names.h"

namespace kiln {
namespace {

TEST(OutputNames, DefaultPatternsRoundTrip) {
  View v;
  v.name = "star";
  EXPECT_EQ(outputStem(v, 12), "star.000012");
  EXPECT_EQ(outputStem(v, 12, 3u), "star.layer03.000012");
  const OutputNamePattern plain("", false), layered("", true);
  const auto p = plain.parse("star.000012");
  ASSERT_TRUE(p);
  EXPECT_EQ(p->view, "star");
  EXPECT_EQ(p->dump, 12u);
  EXPECT_FALSE(p->layer);
  const auto l = layered.parse("star.layer03.1234567");
  ASSERT_TRUE(l);
  EXPECT_EQ(l->view, "star");
  EXPECT_EQ(l->dump, 1234567u);
  EXPECT_EQ(l->layer, 3u);
  EXPECT_FALSE(plain.parse("star.latest"));
  EXPECT_FALSE(plain.parse("star.00012")) << "fewer than six digits is not a dump";
  EXPECT_FALSE(plain.parse("sub/star.000012")) << "{view} never spans folders";
}

TEST(OutputNames, CustomPatternsWithFoldersRoundTrip) {
  View v;
  v.name = "fv";
  v.shellRadii = {0.1, 0.2, 0.3, 0.4};
  v.outputPattern = "shells/{view}/{dump}.L{layer}";
  const OutputNamePattern pattern = OutputNamePattern::of(v);
  for (std::uint32_t layer : {0u, 1u, 2u})
    for (std::uint64_t dump : {0ull, 7ull, 999999ull, 1000000ull}) {
      const std::string stem = outputStem(v, dump, layer);
      const auto parsed = pattern.parse(stem);
      ASSERT_TRUE(parsed) << stem;
      EXPECT_EQ(parsed->view, "fv");
      EXPECT_EQ(parsed->dump, dump);
      EXPECT_EQ(parsed->layer, layer);
    }
  EXPECT_EQ(outputStem(v, "latest", 3u), "shells/fv/latest.L03");
  EXPECT_FALSE(pattern.parse("shells/fv/latest.L03"));
  EXPECT_FALSE(pattern.parse("shells/fv/000001.L03.tile0x0"));
}

TEST(OutputNames, PatternProblemsAreNamed) {
  using ::testing::HasSubstr;
  EXPECT_EQ(outputPatternProblem("", 1), "");
  EXPECT_EQ(outputPatternProblem("{view}/{dump}", 1), "");
  EXPECT_THAT(outputPatternProblem("/abs/{dump}", 1), HasSubstr("relative path"));
  EXPECT_THAT(outputPatternProblem("{view}.{time}.{dump}", 1), HasSubstr("unknown placeholder"));
  EXPECT_THAT(outputPatternProblem("{view}", 1), HasSubstr("expected {dump}"));
  EXPECT_THAT(outputPatternProblem("../{dump}", 1), HasSubstr("'..'"));
  EXPECT_THAT(outputPatternProblem("{view}.{dump}", 3), HasSubstr("expected {layer}"));
}

}  // namespace
}  // namespace kiln
