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
// The estimate: along a ray the renderer's integration error is second
// order in the step H (the Riemann sum of a smooth integrand telescopes, as
// kiln bench accuracy measures), the step squared times the integrand's
// curvature. A block whose integrand (extinction sigma and emission sigma *
// colour, per world length) varies by V over its values (total variation
// through the transfer function, an upper bound of the range along any ray)
// and whose edge is L is taken to curve by V / L^2; its error per world
// length is then kErrorDensity H^2 V / L^2, and a ray through a domain of
// diagonal D gathers at most D times the largest: a block takes the largest
// power-of-two step with D kErrorDensity H^2 V / L^2 <= budget. This is an
// estimate (cancellation along the ray makes the true error smaller, the
// first sample's offset at the volume's faces is not in it): kiln bench
// accuracy reports the largest measured error / budget over its sweep.
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <vector>

namespace kiln::render::raycast {

inline constexpr int kMaxStepLevel = 3;
// The estimate's constant (see above): measured, not derived. The error
// density of a block taken as kErrorDensity H^2 V / L^2 per world length;
// 0.05 keeps the reference star (256^3, thin, budget 1e-2) at a quarter of
// its budget, 0.005 exceeds it 1.8x (kiln compare against 1/32 cell).
inline constexpr double kErrorDensity = 0.05;

// The step from lattice sample k with a block's level, `remaining` samples
// (>= 1) left in the run: a power of two, at most 2^level.
inline std::int64_t budgetStep(std::int64_t k, int level, std::int64_t remaining) {
  const std::int64_t aligned = k | (std::int64_t{1} << kMaxStepLevel);
  const std::int64_t lowest = aligned & -aligned;
  const auto fits = static_cast<std::int64_t>(std::bit_floor(static_cast<std::uint64_t>(remaining)));
  return std::min({std::int64_t{1} << level, lowest, fits});
}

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
  IntegrandVariation(const float* entries, std::size_t count, double step) : prefix_(count, 0.0) {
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
    }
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
