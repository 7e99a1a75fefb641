// SPDX-License-Identifier: Apache-2.0
// Half-float conversion: every one of the 65536 halves survives a round trip,
// and floats round to the nearest half, ties to even.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "kiln/core/half.h"

namespace kiln {
namespace {

TEST(Half, EveryHalfRoundTrips) {
  for (std::uint32_t h = 0; h < 65536; ++h) {
    const auto bits = static_cast<std::uint16_t>(h);
    const float f = floatFromHalf(bits);
    if (std::isnan(f)) {
      EXPECT_TRUE(std::isnan(floatFromHalf(halfFromFloat(f))));
      continue;
    }
    EXPECT_EQ(halfFromFloat(f), bits) << "half 0x" << std::hex << h;
  }
}

TEST(Half, KnownValues) {
  EXPECT_EQ(halfFromFloat(1.0f), 0x3c00);
  EXPECT_EQ(halfFromFloat(-2.0f), 0xc000);
  EXPECT_EQ(halfFromFloat(65504.0f), 0x7bff);
  EXPECT_EQ(halfFromFloat(65520.0f), 0x7c00);  // rounds to infinity
  EXPECT_EQ(halfFromFloat(std::numeric_limits<float>::infinity()), 0x7c00);
  EXPECT_EQ(halfFromFloat(5.9604645e-8f), 0x0001);  // smallest subnormal
  EXPECT_EQ(halfFromFloat(1e-10f), 0x0000);
  EXPECT_EQ(floatFromHalf(0x3555), 0.333251953125f);
}

TEST(Half, RoundsToNearestTiesToEven) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-70000.0f, 70000.0f);
  for (int i = 0; i < 200000; ++i) {
    const float f = i % 2 ? u(rng) : u(rng) * 1e-5f;
    const std::uint16_t h = halfFromFloat(f);
    const float got = floatFromHalf(h);
    if (std::isinf(got)) {
      EXPECT_GE(std::abs(f), 65520.0f);
      continue;
    }
    // No neighbour of the result is nearer to f.
    for (int step : {-1, 1}) {
      const auto neighbour = static_cast<std::uint16_t>(h + step);
      const float other = floatFromHalf(neighbour);
      if (std::isnan(other) || std::isinf(other) || ((neighbour ^ h) & 0x8000)) continue;
      const float dGot = std::abs(got - f), dOther = std::abs(other - f);
      EXPECT_TRUE(dGot < dOther || (dGot == dOther && (h & 1) == 0)) << f;
    }
  }
  // Exact ties: 1 + 2^-11 lies halfway between 1 and 1 + 2^-10; even wins.
  EXPECT_EQ(halfFromFloat(1.0f + 1.0f / 2048), 0x3c00);
  EXPECT_EQ(halfFromFloat(1.0f + 3.0f / 2048), 0x3c02);
}

}  // namespace
}  // namespace kiln
