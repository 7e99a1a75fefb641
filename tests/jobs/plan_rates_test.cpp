// SPDX-License-Identifier: Apache-2.0
// `kiln jobs plan` keeps this machine's measured rates: measured once, read
// back exactly, measured again for another build or CPU (the key), a
// damaged file or --measure, never failing because of the cache.
#include "kiln_test.h"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <tuple>

#include "kiln/core/error.h"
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
  EXPECT_EQ(again.decodeCompositeBytesPerSecond, first.decodeCompositeBytesPerSecond);
  EXPECT_EQ(again.pngPixelsPerSecond, first.pngPixelsPerSecond);
  EXPECT_EQ(again.pngSecondsPerImage, first.pngSecondsPerImage);
  EXPECT_GE(first.pngSecondsPerImage, 0);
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

  // A rate TOML spells as inf (or nan) is no measurement: measured again.
  for (const char* bad : {"inf", "nan", "-inf"}) {
    text = slurp(file);
    const auto rate = text.find("decode_bytes_per_second = ");
    ASSERT_NE(rate, std::string::npos);
    const auto end = text.find('\n', rate);
    text.replace(rate, end - rate, std::string("decode_bytes_per_second = ") + bad);
    std::ofstream(file) << text;
    const MeasuredRates reread = cachedRates(PixelPrecision::F16, false, &note);
    EXPECT_THAT(note, HasSubstr("measured now")) << bad;
    EXPECT_TRUE(std::isfinite(reread.decodeBytesPerSecond)) << bad;
  }

  // A cache folder that cannot be made costs only the measurement.
  std::ofstream(tmp.path() / "file") << "x";
  ::setenv("KILN_CACHE_DIR", (tmp.path() / "file" / "cache").c_str(), 1);
  EXPECT_GT(cachedRates(PixelPrecision::F16, false, &note).decodeBytesPerSecond, 0);
  EXPECT_THAT(note, HasSubstr("not kept"));
  ::unsetenv("KILN_CACHE_DIR");
}

// The measurement's PNG files go to $TMPDIR: one missing, or a file, is named
// (it was a std::filesystem_error, "internal error" at the command line).
TEST(PlanRates, ATemporaryFolderThatCannotHoldTheMeasurementIsNamed) {
  kiln::testing::TempFolder tmp;
  std::ofstream(tmp.path() / "file") << "x";
  const char* was = std::getenv("TMPDIR");
  const std::string saved = was ? was : "";
  for (const std::filesystem::path& bad : {tmp.path() / "missing", tmp.path() / "file"}) {
    ::setenv("TMPDIR", bad.c_str(), 1);
    KILN_EXPECT_THROW_WITH(measureRates(PixelPrecision::F16), IoError, HasSubstr("$TMPDIR " + bad.string() + ": "),
                           HasSubstr("expected a writable folder for the rate measurement's temporary PNG files"));
  }
  if (was) ::setenv("TMPDIR", saved.c_str(), 1);
  else ::unsetenv("TMPDIR");
}

TEST(PlanRates, APlanAddsDecodeCompositeAndEachImagesPixelsAndFile) {
  RunShape shape;
  shape.ranks = 8;
  shape.teams = 8;
  shape.precision = PixelPrecision::F16;
  shape.views = {{1000, 500, 4, 2.0, 3}};  // 3 views of 4 layers, 2 partial pixels per image pixel
  shape.finishRanks = {1, 4};
  MeasuredRates rates;
  rates.encodeBytesPerSecond = 1e8;
  rates.decodeBytesPerSecond = 1e9;
  rates.compositeBytesPerSecond = 4e9;
  rates.decodeCompositeBytesPerSecond = 0.8e9;
  rates.pngPixelsPerSecond = 2e7;
  rates.pngSecondsPerImage = 0.01;
  rates.storedOverRaw = 0.5;
  const PlanResult plan = planRun(shape, rates);
  EXPECT_EQ(plan.images, 12);
  // Footprints of 1000*500*2/8 pixels in 16^2 tiles, with their edge tiles.
  const double side = std::sqrt(1000.0 * 500 * 2 / 8);
  const double partialPixels = 12 * 1000.0 * 500 * 2 * std::pow((side + 16) / side, 2);
  EXPECT_NEAR(plan.partialPixels, partialPixels, 1e-6 * partialPixels);
  // Each partial decoded and composited in one pass (the finish's leaf).
  const double seconds = partialPixels * 8 / 0.8e9 + 12 * (1000.0 * 500 / 2e7 + 0.01);
  EXPECT_NEAR(plan.cpuSecondsPerDump, seconds, 1e-9 * seconds);
  ASSERT_EQ(plan.secondsPerDump.size(), 2u);
  EXPECT_NEAR(plan.secondsPerDump[1].second, seconds / 4, 1e-9 * seconds);
  // Layers times views past an int: counted, not wrapped around.
  RunShape many = shape;
  many.views = {{16, 16, 100000, 2.0, 100000}};
  EXPECT_EQ(planRun(many, rates).images, 10000000000LL);
  // A shape no run has is refused, not planned as infinities or negatives.
  for (const auto& [ranks, teams, finish] : {std::tuple{0LL, 1LL, 1}, {-3LL, 8LL, 1}, {10LL, 100LL, 1}, {8LL, 0LL, 1},
                                             {8LL, 8LL, 0}}) {
    RunShape bad = shape;
    bad.ranks = ranks, bad.teams = teams, bad.finishRanks = {1, finish};
    KILN_EXPECT_THROW_WITH(planRun(bad, rates), InvalidArgument, HasSubstr("expected"));
  }
}

}  // namespace
}  // namespace kiln::jobs
