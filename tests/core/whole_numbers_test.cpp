// SPDX-License-Identifier: Apache-2.0
// Numbers typed on a command line or set in the environment are the whole
// text and fit: what sscanf and strtol read as "1x" -> 1 and 2^32 + 1 -> 1
// (or 2^64 + 1 -> 1) is no number.
#include "kiln_test.h"

#include <cstdint>
#include <string_view>
#include <vector>

#include "kiln/core/whole_numbers.h"

namespace kiln {
namespace {

TEST(WholeNumbers, TheWholeTextOrNothing) {
  EXPECT_EQ(wholeInteger("42"), 42);
  EXPECT_EQ(wholeInteger("-7"), -7);
  EXPECT_EQ(wholeInteger("9223372036854775807"), INT64_MAX);
  for (const char* bad : {"", "1x", " 1", "1 ", "+1", "0x10", "1.5", "18446744073709551617", "9223372036854775808"})
    EXPECT_FALSE(wholeInteger(bad)) << bad;
  EXPECT_FALSE(wholeInteger("0", 1, 10));
  EXPECT_FALSE(wholeInteger("11", 1, 10));
  EXPECT_EQ(wholeInt("2147483647"), 2147483647);
  EXPECT_FALSE(wholeInt("4294967297"));  // sscanf's %d made this 1
  EXPECT_FALSE(wholeInt("0", 1));

  EXPECT_EQ(wholeFiniteNumber("2.5e-3"), 2.5e-3);
  EXPECT_EQ(wholeFiniteNumber("-1"), -1.0);
  for (const char* bad : {"", "1,", "3junk", "inf", "nan", "1e999", " 1"}) EXPECT_FALSE(wholeFiniteNumber(bad)) << bad;
}

TEST(WholeNumbers, FieldsKeepTheirEmptiesSoCountsAreExact) {
  using Fields = std::vector<std::string_view>;
  EXPECT_EQ(splitFields("1,2,3", ','), (Fields{"1", "2", "3"}));
  EXPECT_EQ(splitFields("1,,2,", ','), (Fields{"1", "", "2", ""}));
  EXPECT_EQ(splitFields("", 'x'), (Fields{""}));
}

}  // namespace
}  // namespace kiln
