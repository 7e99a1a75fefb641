// SPDX-License-Identifier: Apache-2.0
// Pre-integrated classification (Engel, Kraus and Ertl 2001): the colour and
// opacity of one step whose value goes linearly from `front` to `back`, as
// the exact emission-absorption integral over the step (self-attenuation
// included), looked up in a table over (front, back) built once per
// transfer function and step. A narrow peak of the transfer function that a
// step crosses is then integrated, not stepped over.
#pragma once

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

  // Premultiplied r, g, b, a of entry (front, back) at ((front * kEntries) + back) * 4.
  const float* data() const { return &entries_.front().r; }
  const std::vector<StraightRgba>& samples() const { return samples_; }
  double exponent() const { return exponent_; }
  // The nearest entry to positions in [0, kEntries - 1].
  const PremultipliedRgba& at(float front, float back) const {
    return entries_[static_cast<std::size_t>(static_cast<int>(front + 0.5f) * kEntries + static_cast<int>(back + 0.5f))];
  }

 private:
  std::vector<StraightRgba> samples_;
  double exponent_;
  std::vector<PremultipliedRgba> entries_;
};

}  // namespace kiln::render::raycast
