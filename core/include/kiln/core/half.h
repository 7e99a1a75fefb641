// SPDX-License-Identifier: Apache-2.0
// IEEE binary16 <-> binary32, round to nearest even. Written out because
// _Float16 is missing on compilers kiln supports (clang < 15, older GCC) and
// F16C instructions are not on every machine a solver runs on.
#pragma once

#include <cstdint>
#include <cstring>

namespace kiln {

inline std::uint16_t halfFromFloat(float f) {
  std::uint32_t x;
  std::memcpy(&x, &f, 4);
  const auto sign = static_cast<std::uint16_t>((x >> 16) & 0x8000u);
  const std::uint32_t magnitude = x & 0x7fffffffu;
  if (magnitude >= 0x7f800000u)  // Inf or NaN (NaN stays a quiet NaN)
    return static_cast<std::uint16_t>(sign | (magnitude > 0x7f800000u ? 0x7e00u : 0x7c00u));
  if (magnitude >= 0x477ff000u)  // 65520 and up round to infinity
    return static_cast<std::uint16_t>(sign | 0x7c00u);
  if (magnitude < 0x38800000u) {   // below 2^-14: a subnormal half (or zero)
    if (magnitude < 0x33000000u) return sign;  // below 2^-25: rounds to zero
    // value = m * 2^(e - 150); in units of 2^-24 that is m >> (126 - e), rounded to nearest even.
    const std::uint32_t e = magnitude >> 23, m = (magnitude & 0x7fffffu) | 0x800000u;
    const std::uint32_t shift = 126 - e, halfway = 1u << (shift - 1), rest = m & ((1u << shift) - 1);
    std::uint32_t h = m >> shift;
    if (rest > halfway || (rest == halfway && (h & 1u))) ++h;
    return static_cast<std::uint16_t>(sign | h);
  }
  const std::uint32_t exponent = (magnitude >> 23) - 127 + 15;
  const std::uint32_t mantissa = magnitude & 0x7fffffu;
  std::uint32_t h = (exponent << 10) | (mantissa >> 13);
  const std::uint32_t rest = mantissa & 0x1fffu;
  if (rest > 0x1000u || (rest == 0x1000u && (h & 1u))) ++h;  // a carry into the exponent is right
  return static_cast<std::uint16_t>(sign | h);
}

inline float floatFromHalf(std::uint16_t h) {
  const std::uint32_t sign = static_cast<std::uint32_t>(h & 0x8000u) << 16;
  const std::uint32_t exponent = (h >> 10) & 0x1fu;
  const std::uint32_t mantissa = h & 0x3ffu;
  if (exponent == 0) {  // zero or subnormal: mantissa * 2^-24, exact
    const float f = static_cast<float>(mantissa) * (1.0f / 16777216.0f);
    return sign ? -f : f;
  }
  const std::uint32_t bits =
      sign | (exponent == 31 ? 0x7f800000u | (mantissa << 13) : ((exponent + 112) << 23) | (mantissa << 13));
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

}  // namespace kiln
