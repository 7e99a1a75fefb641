// SPDX-License-Identifier: Apache-2.0
// Classification: how a cell value becomes colour and opacity. Colours are
// straight (not premultiplied); alpha is the opacity of a segment of the
// view's opacityUnitLength, corrected by the renderer for its actual step.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace kiln::render {

struct StraightRgba {
  float r = 0, g = 0, b = 0, a = 0;
  friend bool operator==(const StraightRgba&, const StraightRgba&) = default;
};

// 256 entries, indexed by a 1-byte scaled cell value.
using ColorTable = std::array<StraightRgba, 256>;

// Piecewise-linear in the normalized value f in [0, 1], clamped outside.
class TransferFunction {
 public:
  struct ColorPoint {
    float f;
    float r, g, b;
  };
  struct OpacityPoint {
    float f;
    float a;
  };

  TransferFunction(std::vector<ColorPoint> color, std::vector<OpacityPoint> opacity);

  // A grey ramp with a linear opacity ramp: a simple default.
  static TransferFunction ramp(float maxOpacity);

  StraightRgba evaluate(float f) const;
  const std::vector<ColorPoint>& colorPoints() const { return color_; }
  const std::vector<OpacityPoint>& opacityPoints() const { return opacity_; }

 private:
  std::vector<ColorPoint> color_;
  std::vector<OpacityPoint> opacity_;
};

// Samples a transfer function into a 256-entry color table (entry i at f = i/255).
ColorTable bakeColorTable(const TransferFunction& transfer);

}  // namespace kiln::render
