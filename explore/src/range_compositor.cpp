// SPDX-License-Identifier: Apache-2.0
#include "kiln/explore/range_compositor.h"

#include <algorithm>
#include <bit>
#include <cmath>

#include <fmt/format.h>

#include "kiln/core/error.h"

namespace kiln::explore {
namespace {

constexpr float kScale = 65535.0f, kInverse = 1.0f / 65535.0f;

std::uint16_t quantize(float v) { return static_cast<std::uint16_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * kScale)); }

std::vector<std::uint16_t> store(const std::vector<PremultipliedRgba>& pixels) {
  std::vector<std::uint16_t> out(pixels.size() * 4);
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    out[4 * i + 0] = quantize(pixels[i].r);
    out[4 * i + 1] = quantize(pixels[i].g);
    out[4 * i + 2] = quantize(pixels[i].b);
    out[4 * i + 3] = quantize(pixels[i].a);
  }
  return out;
}

}  // namespace

RangeCompositor::RangeCompositor(const std::vector<RgbaImage>& frontToBack) {
  n_ = static_cast<int>(frontToBack.size());
  if (n_ < 1) throw InvalidArgument("range compositor: no layers; expected at least one");
  width_ = frontToBack.front().width;
  height_ = frontToBack.front().height;
  for (const RgbaImage& l : frontToBack)
    if (l.width != width_ || l.height != height_)
      throw InvalidArgument(fmt::format("range compositor: a {}x{} layer among {}x{} ones", l.width, l.height, width_,
                                        height_));
  levels_ = std::max(1, static_cast<int>(std::bit_width(static_cast<unsigned>(n_ - 1))));
  table_.resize(static_cast<std::size_t>(levels_ + 1) * n_);
  for (int i = 0; i < n_; ++i) table_[static_cast<std::size_t>(i)] = store(frontToBack[i].pixels);
  // Level h: blocks of 2^h layers. Left halves hold i..mid-1 (built from the
  // middle outwards, i in front), right halves mid..i (i behind).
  std::vector<PremultipliedRgba> accumulator;
  for (int h = 2; h <= levels_; ++h) {
    const int block = 1 << h, half = block / 2;
    for (int start = 0; start < n_; start += block) {
      const int mid = start + half;
      if (mid >= n_) continue;  // no range crosses this middle
      accumulator.assign(static_cast<std::size_t>(width_) * height_, PremultipliedRgba{});
      for (int i = mid - 1; i >= start; --i) {
        for (std::size_t p = 0; p < accumulator.size(); ++p) accumulator[p] = over(frontToBack[i].pixels[p], accumulator[p]);
        table_[static_cast<std::size_t>(h) * n_ + i] = store(accumulator);
      }
      accumulator.assign(accumulator.size(), PremultipliedRgba{});
      for (int i = mid; i < std::min(start + block, n_); ++i) {
        for (std::size_t p = 0; p < accumulator.size(); ++p) accumulator[p] = over(accumulator[p], frontToBack[i].pixels[p]);
        table_[static_cast<std::size_t>(h) * n_ + i] = store(accumulator);
      }
    }
  }
}

std::size_t RangeCompositor::tableBytes() const {
  std::size_t bytes = 0;
  for (const Stored& s : table_) bytes += s.size() * sizeof(std::uint16_t);
  return bytes;
}

template <typename Emit>
void RangeCompositor::forRange(int first, int last, Emit&& emit) const {
  if (first < 0 || last >= n_ || first > last)
    throw InvalidArgument(fmt::format("layer range {}..{}; expected 0 <= first <= last < {}", first, last, n_));
  const std::size_t pixels = static_cast<std::size_t>(width_) * height_;
  if (first == last) {
    const std::uint16_t* a = table_[static_cast<std::size_t>(first)].data();
#pragma omp parallel for schedule(static) if (pixels > (1u << 18))
    for (std::size_t p = 0; p < pixels; ++p)
      emit(p, PremultipliedRgba{a[4 * p] * kInverse, a[4 * p + 1] * kInverse, a[4 * p + 2] * kInverse,
                                a[4 * p + 3] * kInverse});
    return;
  }
  // The level whose blocks put first and last in different halves.
  const int h = static_cast<int>(std::bit_width(static_cast<unsigned>(first ^ last)));
  const std::uint16_t* front = (h == 1 ? table_[static_cast<std::size_t>(first)] : entry(h, first)).data();
  const std::uint16_t* back = (h == 1 ? table_[static_cast<std::size_t>(last)] : entry(h, last)).data();
#pragma omp parallel for schedule(static) if (pixels > (1u << 18))
  for (std::size_t p = 0; p < pixels; ++p) {
    const float t = 1.0f - front[4 * p + 3] * kInverse;
    emit(p, PremultipliedRgba{(front[4 * p] + t * back[4 * p]) * kInverse, (front[4 * p + 1] + t * back[4 * p + 1]) * kInverse,
                              (front[4 * p + 2] + t * back[4 * p + 2]) * kInverse,
                              (front[4 * p + 3] + t * back[4 * p + 3]) * kInverse});
  }
}

RgbaImage RangeCompositor::composite(int first, int last) const {
  RgbaImage out(width_, height_);
  forRange(first, last, [&](std::size_t p, PremultipliedRgba v) { out.pixels[p] = v; });
  return out;
}

std::vector<std::uint8_t> RangeCompositor::compositeRgba8(int first, int last, PremultipliedRgba background) const {
  std::vector<std::uint8_t> out(static_cast<std::size_t>(width_) * height_ * 4);
  const auto byte = [](float v) { return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f)); };
  forRange(first, last, [&](std::size_t p, PremultipliedRgba v) {
    const PremultipliedRgba c = over(v, background);
    // Straight colour for the canvas; opaque backgrounds make it the premultiplied one.
    const float a = c.a > 0 ? c.a : 1.0f;
    out[4 * p] = byte(c.r / a), out[4 * p + 1] = byte(c.g / a), out[4 * p + 2] = byte(c.b / a), out[4 * p + 3] = byte(c.a);
  });
  return out;
}

RgbaImage downscale(const RgbaImage& image, int factor) {
  if (factor <= 1) return image;
  RgbaImage out(std::max(1, image.width / factor), std::max(1, image.height / factor));
  const float weight = 1.0f / static_cast<float>(factor * factor);
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) {
      PremultipliedRgba sum{};
      for (int dy = 0; dy < factor; ++dy)
        for (int dx = 0; dx < factor; ++dx) {
          const PremultipliedRgba& p = image.at(std::min(image.width - 1, x * factor + dx),
                                                std::min(image.height - 1, y * factor + dy));
          sum = {sum.r + p.r, sum.g + p.g, sum.b + p.b, sum.a + p.a};
        }
      out.at(x, y) = {sum.r * weight, sum.g * weight, sum.b * weight, sum.a * weight};
    }
  return out;
}

}  // namespace kiln::explore
