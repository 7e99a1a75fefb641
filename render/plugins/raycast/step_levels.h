// SPDX-License-Identifier: Apache-2.0
// The error budget's step choice (View::maxError). Each empty-space block of
// cells gets a level m: rays step 2^m lattice samples at a time through it.
// A step from sample k takes min(2^m, the largest power of two dividing k
// (at most 2^kMaxStepLevel), the largest power of two that stays within the
// run), so every step starts on the coarser lattice of its size and the
// steps of a run tile exactly its samples: bricks still take each part of a
// ray once, and two splits differ only where they chose other levels (each
// within the budget). Levels are lowered to their neighbours' least, so a
// step that leaves its block lands where that step is allowed too.
//
// The estimate. Along a ray the renderer's integration error is second
// order in the step H (the Riemann sum of a smooth integrand telescopes, and
// a budgeted step is sampled at its middle, which needs no telescoping). A
// block whose integrand (extinction sigma and emission sigma * colour, per
// world length) varies by V over its values (total variation through the
// transfer function: an upper bound of the change along any ray through it)
// and whose edge is L is taken to curve by V / L^2, so its error per world
// length is c H^2 V / L^2; a ray through a domain of diagonal D gathers at
// most D times the largest: a block takes the largest power-of-two step with
// D c H^2 V / L^2 <= budget. c is measured, not derived. It is an estimate:
// kiln bench accuracy reports the largest measured error / budget; the first
// sample's offset at the volume's faces is not in it (the blocks there are
// reported when it alone may exceed the budget). Measured and rejected: the
// variation under a square root (half the samples of the uniform step of
// equal RMSE on Marschner-Lobb at 256^3, but 5x over budget at 64^3).
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <vector>

namespace kiln::render::raycast {

inline constexpr int kMaxStepLevel = 3;
// The estimate's constant c (see above), measured: the reference star and
// Marschner-Lobb stay within their budgets at 64^3 (kiln bench accuracy) and
// the star at 256^3 (a budget of 1e-2: a quarter of it; c = 0.005 exceeds it 1.8x).
inline constexpr double kErrorDensity = 0.05;

// The step from lattice sample k with a block's level, `remaining` samples
// (>= 1) left in the run: a power of two, at most 2^level.
inline std::int64_t budgetStep(std::int64_t k, int level, std::int64_t remaining) {
  const std::int64_t aligned = k | (std::int64_t{1} << kMaxStepLevel);
  const std::int64_t lowest = aligned & -aligned;
  const auto fits = static_cast<std::int64_t>(std::bit_floor(static_cast<std::uint64_t>(remaining)));
  return std::min({std::int64_t{1} << level, lowest, fits});
}

// The lattice sample that stands for a step of `samples` from k: its
// middle (k itself for one sample). Left ends would leave a first-order
// error wherever two step lengths meet (a left Riemann sum is second order
// only while its step is constant, by telescoping); middles are second
// order whatever the steps, and stay on the lattice (k + samples / 2).
inline std::int64_t budgetSamplePosition(std::int64_t k, std::int64_t samples) { return k + samples / 2; }

// What the level choice needs from the view and brick.
struct StepBudget {
  double maxError = 0;          // 0: no budget, every level 0
  double step = 0;              // the lattice step (world)
  double blockLength = 0;       // a block's shortest edge (world)
  double domainDiagonal = 0;    // the longest ray through the domain (world)
  int maxLevel = 0;             // 2^maxLevel steps stay within a block's edge
  bool active() const { return maxError > 0 && maxLevel > 0; }
};

// Total variation of the integrand over value ranges, from the point-sampled
// table (premultiplied, corrected for one lattice step): O(1) per block.
class IntegrandVariation {
 public:
  // `entries`: r, g, b, a per table position; `step`: what they are corrected for.
  IntegrandVariation(const float* entries, std::size_t count, double step) : prefix_(count, 0.0), first_(count, 0.0) {
    double previous[4] = {0, 0, 0, 0};
    for (std::size_t i = 0; i < count; ++i) {
      const float* e = entries + 4 * i;
      const double alpha = std::min(static_cast<double>(e[3]), 1.0 - 1e-7);
      const double sigma = -std::log1p(-alpha) / step;
      // Emission per world length: sigma times the straight colour.
      const double k = alpha > 0 ? sigma / alpha : 1.0 / step;
      const double q[4] = {e[0] * k, e[1] * k, e[2] * k, sigma};
      double change = 0;
      for (int c = 0; c < 4; ++c) change = std::max(change, i ? std::abs(q[c] - previous[c]) : 0.0), previous[c] = q[c];
      prefix_[i] = (i ? prefix_[i - 1] : 0.0) + change;
      first_[i] = std::max({q[0], q[1], q[2], q[3]});
    }
  }
  // An upper bound of the integrand (largest channel, per world length) over positions lo <= hi.
  double largest(float lo, float hi) const {
    const auto last = static_cast<float>(prefix_.size() - 1);
    return first_[static_cast<std::size_t>(std::clamp(std::floor(lo), 0.0f, last))] + over(lo, hi);
  }
  // Between table positions lo <= hi (clamped into the table).
  double over(float lo, float hi) const {
    const auto last = static_cast<float>(prefix_.size() - 1);
    const auto i = static_cast<std::size_t>(std::clamp(std::floor(lo), 0.0f, last));
    const auto j = static_cast<std::size_t>(std::clamp(std::ceil(hi), 0.0f, last));
    return prefix_[j] - prefix_[i];
  }

 private:
  std::vector<double> prefix_;
  std::vector<double> first_;
};

// The level of a block whose integrand varies by `variation`; `short` set
// when even the lattice step is estimated over the budget.
inline int budgetLevel(const StepBudget& b, double variation, bool& overBudget) {
  overBudget = false;
  if (!b.active()) return 0;
  if (!(variation > 0)) return b.maxLevel;
  const double L = b.blockLength;
  const double largest = L * std::sqrt(b.maxError / (kErrorDensity * std::max(b.domainDiagonal, L) * variation));
  if (largest < b.step) {
    overBudget = true;
    return 0;
  }
  return std::clamp(static_cast<int>(std::floor(std::log2(largest / b.step))), 0, b.maxLevel);
}

}  // namespace kiln::render::raycast
