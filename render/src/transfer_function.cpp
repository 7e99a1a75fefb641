// SPDX-License-Identifier: Apache-2.0
#include "kiln/render/transfer_function.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "kiln/core/error.h"

namespace kiln::render {
namespace {

template <class Point>
void checkPoints(const std::vector<Point>& points, const char* what) {
  if (points.empty()) throw InvalidArgument(fmt::format("transfer function: {} has no points", what));
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!std::isfinite(points[i].f))
      throw InvalidArgument(fmt::format("transfer function: {} point {} has a non-finite f", what, i));
    if (i > 0 && points[i].f < points[i - 1].f)
      throw InvalidArgument(fmt::format("transfer function: {} point {} has f {} < {}; expected ascending f",
                                        what, i, points[i].f, points[i - 1].f));
  }
}

// Index of the segment [i, i+1] holding f and the weight of point i+1.
template <class Point>
std::pair<std::size_t, float> locate(const std::vector<Point>& points, float f) {
  if (points.size() == 1 || f <= points.front().f) return {0, 0.0f};
  if (f >= points.back().f) return {points.size() - 2, 1.0f};
  auto upper = std::upper_bound(points.begin(), points.end(), f, [](float v, const Point& p) { return v < p.f; });
  const std::size_t i = static_cast<std::size_t>(upper - points.begin()) - 1;
  const float span = points[i + 1].f - points[i].f;
  return {i, span > 0 ? (f - points[i].f) / span : 1.0f};
}

}  // namespace

TransferFunction::TransferFunction(std::vector<ColorPoint> color, std::vector<OpacityPoint> opacity)
    : color_(std::move(color)), opacity_(std::move(opacity)) {
  checkPoints(color_, "color");
  checkPoints(opacity_, "opacity");
  // Straight colours are fractions: one above 1 (or NaN) would make every
  // premultiplied pixel it touches brighter than its alpha allows.
  for (std::size_t i = 0; i < color_.size(); ++i)
    for (const auto& [name, v] : {std::pair{"r", color_[i].r}, {"g", color_[i].g}, {"b", color_[i].b}})
      if (!(v >= 0 && v <= 1))
        throw InvalidArgument(
            fmt::format("transfer function: color point {} has {} = {}; expected 0 <= r, g, b <= 1", i, name, v));
  for (std::size_t i = 0; i < opacity_.size(); ++i)
    if (!(opacity_[i].a >= 0 && opacity_[i].a <= 1))
      throw InvalidArgument(fmt::format("transfer function: opacity point {} has a = {}; expected 0 <= a <= 1", i,
                                        opacity_[i].a));
}

TransferFunction TransferFunction::ramp(float maxOpacity) {
  return TransferFunction({{0, 0, 0, 0}, {1, 1, 1, 1}}, {{0, 0}, {1, maxOpacity}});
}

StraightRgba TransferFunction::evaluate(float f) const {
  StraightRgba out;
  if (color_.size() == 1) {
    out.r = color_[0].r, out.g = color_[0].g, out.b = color_[0].b;
  } else {
    auto [i, w] = locate(color_, f);
    const ColorPoint &p = color_[i], &q = color_[i + 1];
    out.r = p.r + w * (q.r - p.r);
    out.g = p.g + w * (q.g - p.g);
    out.b = p.b + w * (q.b - p.b);
  }
  if (opacity_.size() == 1) {
    out.a = opacity_[0].a;
  } else {
    auto [i, w] = locate(opacity_, f);
    out.a = opacity_[i].a + w * (opacity_[i + 1].a - opacity_[i].a);
  }
  return out;
}

ColorTable bakeColorTable(const TransferFunction& transfer) {
  ColorTable table;
  for (int i = 0; i < 256; ++i) table[static_cast<std::size_t>(i)] = transfer.evaluate(static_cast<float>(i) / 255.0f);
  return table;
}

}  // namespace kiln::render
