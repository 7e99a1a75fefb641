// SPDX-License-Identifier: Apache-2.0
// "over" on premultiplied pixels: exact values with dyadic colours (IceT's
// trick), associativity, and the opaque/transparent limits.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "kiln/core/pixel.h"

namespace kiln {
namespace {

TEST(Over, OpaqueFrontHidesBack) {
  const PremultipliedRgba front{0.25f, 0.5f, 0.75f, 1.0f}, back{1, 1, 1, 1};
  EXPECT_EQ(over(front, back), front);
}

TEST(Over, TransparentFrontPassesBack) {
  const PremultipliedRgba back{0.25f, 0.5f, 0.125f, 0.5f};
  EXPECT_EQ(over(PremultipliedRgba{}, back), back);
}

TEST(Over, HalfOverHalfIsExact) {
  const PremultipliedRgba front{0.25f, 0.0f, 0.0f, 0.5f}, back{0.0f, 0.5f, 0.0f, 0.5f};
  EXPECT_EQ(over(front, back), (PremultipliedRgba{0.25f, 0.25f, 0.0f, 0.75f}));
}

TEST(Over, IsAssociativeExactlyOnDyadicPixels) {
  const float levels[] = {0.0f, 0.25f, 0.5f, 0.75f, 1.0f};
  for (float a1 : levels)
    for (float a2 : levels)
      for (float a3 : levels) {
        const PremultipliedRgba p{a1 * 0.5f, a1 * 0.25f, a1, a1}, q{a2, a2 * 0.5f, 0, a2}, r{0, a3 * 0.75f, a3, a3};
        EXPECT_EQ(over(over(p, q), r), over(p, over(q, r))) << a1 << " " << a2 << " " << a3;
      }
}

TEST(Over, IsAssociativeWithinRoundingOnRandomPixels) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const auto pixel = [&] {
    const float a = u(rng);
    return PremultipliedRgba{a * u(rng), a * u(rng), a * u(rng), a};
  };
  for (int i = 0; i < 10000; ++i) {
    const PremultipliedRgba p = pixel(), q = pixel(), r = pixel();
    const PremultipliedRgba left = over(over(p, q), r), right = over(p, over(q, r));
    EXPECT_NEAR(left.r, right.r, 2e-7f);
    EXPECT_NEAR(left.a, right.a, 2e-7f);
    EXPECT_LE(left.r, left.a + 1e-7f);  // stays premultiplied
  }
}

TEST(PixelFinite, RejectsNanAndInf) {
  EXPECT_TRUE(isFinite({0.1f, 0.2f, 0.3f, 0.4f}));
  EXPECT_FALSE(isFinite({std::nanf(""), 0, 0, 0}));
  EXPECT_FALSE(isFinite({0, 0, 0, std::numeric_limits<float>::infinity()}));
}

}  // namespace
}  // namespace kiln
