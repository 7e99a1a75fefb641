// SPDX-License-Identifier: Apache-2.0
// `kiln jobs plan` keeps this machine's measured rates: measured once, read
// back exactly, measured again for another build or CPU (the key), a
// damaged file or --measure, never failing because of the cache.
#include "kiln_test.h"

#include <cstdlib>
#include <fstream>

#include "kiln/jobs/job_plan.h"

namespace kiln::jobs {
namespace {

using ::testing::HasSubstr;

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), {}};
}

TEST(PlanRates, MeasuredOnceThenReadBackUntilTheKeyChanges) {
  kiln::testing::TempFolder tmp;
  ::setenv("KILN_CACHE_DIR", (tmp.path() / "cache").c_str(), 1);
  EXPECT_EQ(ratesCacheFolder(), tmp.path() / "cache");
  std::string note;
  const MeasuredRates first = cachedRates(PixelPrecision::F16, false, &note);
  EXPECT_THAT(note, HasSubstr("measured now"));
  const std::filesystem::path file = tmp.path() / "cache" / "rates-f16.toml";
  ASSERT_TRUE(std::filesystem::exists(file));
  EXPECT_GT(first.decodeBytesPerSecond, 0);

  const MeasuredRates again = cachedRates(PixelPrecision::F16, false, &note);
  EXPECT_THAT(note, HasSubstr("measured earlier"));
  EXPECT_EQ(again.encodeBytesPerSecond, first.encodeBytesPerSecond);
  EXPECT_EQ(again.decodeBytesPerSecond, first.decodeBytesPerSecond);
  EXPECT_EQ(again.compositeBytesPerSecond, first.compositeBytesPerSecond);
  EXPECT_EQ(again.pngPixelsPerSecond, first.pngPixelsPerSecond);
  EXPECT_EQ(again.storedOverRaw, first.storedOverRaw);

  // Another precision has its own file.
  (void)cachedRates(PixelPrecision::U8, false, &note);
  EXPECT_THAT(note, HasSubstr("measured now"));

  // Another build or machine: the key differs, so the rates are measured again.
  std::string text = slurp(file);
  const auto at = text.find("key = ");
  ASSERT_NE(at, std::string::npos);
  text.insert(at + 7, "another CPU ");  // inside the quotes
  std::ofstream(file) << text;
  (void)cachedRates(PixelPrecision::F16, false, &note);
  EXPECT_THAT(note, HasSubstr("measured now"));

  // Damaged, or asked for: measured again and rewritten.
  std::ofstream(file) << "key = [unterminated";
  (void)cachedRates(PixelPrecision::F16, false, &note);
  EXPECT_THAT(note, HasSubstr("measured now"));
  (void)cachedRates(PixelPrecision::F16, false, &note);
  EXPECT_THAT(note, HasSubstr("measured earlier"));
  (void)cachedRates(PixelPrecision::F16, true, &note);
  EXPECT_THAT(note, HasSubstr("measured now"));

  // A cache folder that cannot be made costs only the measurement.
  std::ofstream(tmp.path() / "file") << "x";
  ::setenv("KILN_CACHE_DIR", (tmp.path() / "file" / "cache").c_str(), 1);
  EXPECT_GT(cachedRates(PixelPrecision::F16, false, &note).decodeBytesPerSecond, 0);
  EXPECT_THAT(note, HasSubstr("not kept"));
  ::unsetenv("KILN_CACHE_DIR");
}

}  // namespace
}  // namespace kiln::jobs
