// SPDX-License-Identifier: Apache-2.0
// Front-to-back accumulation of samples along one ray.
#pragma once

#include <cmath>

#include "kiln/core/pixel.h"

namespace kiln::render::raycast {

// thin nor thick material loses precision in float: below half opacity the
// alpha accumulates (a += (1 - a) s.a keeps tiny opacities), above it the
// transmittance does (T -= T s.a keeps T's relative precision near 0, where
// a += ... would stall at float's spacing below 1). At the switch T = 1 - a
// exactly. The packet kernels do the same per lane, compensation included.
struct Compensation {
  float r = 0, g = 0, b = 0;
};

inline void kahanAdd(float& sum, float& comp, float term) {
  const float y = term - comp, t = sum + y;
  comp = (t - sum) - y;
  sum = t;
}

inline void accumulate(PremultipliedRgba& acc, float& transmittance, Compensation& c, const PremultipliedRgba& s) {
  const bool thick = acc.a >= 0.5f;
  const float transmit = thick ? transmittance : 1.0f - acc.a;
  // Colour sums are compensated (Kahan): thousands of tiny terms behind
  // thick material would otherwise round away against a sum near 1.
  kahanAdd(acc.r, c.r, transmit * s.r), kahanAdd(acc.g, c.g, transmit * s.g), kahanAdd(acc.b, c.b, transmit * s.b);
  if (thick) {
    transmittance = std::fma(-transmittance, s.a, transmittance);
    acc.a = 1.0f - transmittance;
  } else {
    acc.a = std::fma(transmit, s.a, acc.a);
    transmittance = 1.0f - acc.a;
  }
}

}  // namespace kiln::render::raycast
