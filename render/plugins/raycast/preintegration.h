// SPDX-License-Identifier: Apache-2.0
// Pre-integrated classification (Engel, Kraus and Ertl 2001): the colour and
// opacity of one step whose value goes linearly from `front` to `back`, as
// the exact emission-absorption integral over the step (self-attenuation
// included), looked up in a table over (front, back) built once per
// transfer function and step. A narrow peak of the transfer function that a
// step crosses is then integrated, not stepped over.
#pragma once

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "kiln/core/pixel.h"
#include "kiln/render/transfer_function.h"

namespace kiln::render::raycast {

class PreIntegrationTable {
 public:
  // Table positions per axis: the transfer function is taken linear between
  // them (for 1-byte cells every half byte level).
  static constexpr int kEntries = 511;

  // `samples`: kEntries straight colours, alpha per opacity unit length, at
  // evenly spaced positions 0 .. kEntries - 1; `exponent`: step / unit.
  // Tables are shared across bricks, prepares and threads: the last few
  // built are kept (a view's bricks all ask for the same one).
  static std::shared_ptr<const PreIntegrationTable> get(const std::vector<StraightRgba>& samples, double exponent);

  PreIntegrationTable(const std::vector<StraightRgba>& samples, double exponent);

  // Positions [from, to] of the transfer function's transparent runs: every
  // entry with both ends in one run is exactly zero (checked when built).
  // A step whose four bilinear entries all lie in one adds nothing, so the
  // packet kernel need not read them (the table, 4 MiB, is mostly out of cache).
  struct ClearRun {
    int from = 0, to = 0;
  };
  const std::vector<ClearRun>& clearRuns() const { return clearRuns_; }

  // Premultiplied r, g, b, a of entry (front, back) at ((front * kEntries) + back) * 4.
  const float* data() const { return &entries_.front().r; }
  const std::vector<StraightRgba>& samples() const { return samples_; }
  double exponent() const { return exponent_; }
  // Bilinear between the four entries around positions in [0, kEntries - 1]:
  // the nearest entry would move a narrow band's crossing by up to half a
  // position at each end (and, for short steps, its weight by 1/d).
  PremultipliedRgba at(float front, float back) const {
    const float f0 = std::min(std::floor(front), static_cast<float>(kEntries - 2));
    const float b0 = std::min(std::floor(back), static_cast<float>(kEntries - 2));
    const float wf = front - f0, wb = back - b0;
    const std::size_t i = static_cast<std::size_t>(f0) * kEntries + static_cast<std::size_t>(b0);
    const PremultipliedRgba &p = entries_[i], &q = entries_[i + 1], &u = entries_[i + kEntries],
                            &v = entries_[i + kEntries + 1];
    const auto mix = [&](float PremultipliedRgba::*c) {
      const float near = p.*c + wb * (q.*c - p.*c), far = u.*c + wb * (v.*c - u.*c);
      return near + wf * (far - near);
    };
    return {mix(&PremultipliedRgba::r), mix(&PremultipliedRgba::g), mix(&PremultipliedRgba::b),
            mix(&PremultipliedRgba::a)};
  }

 private:
  void findClearRuns();

  std::vector<StraightRgba> samples_;
  double exponent_;
  std::vector<PremultipliedRgba> entries_;
  std::vector<ClearRun> clearRuns_;  // longest first
};

}  // namespace kiln::render::raycast
