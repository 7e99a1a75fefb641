// SPDX-License-Identifier: Apache-2.0
#include "kiln/explore/range_compositor.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <new>

#include <fmt/format.h>

#include "kiln/core/error.h"
#include "kiln/core/huge_pages.h"

namespace kiln::explore {
namespace {

constexpr float kScale = 65535.0f, kInverse = 1.0f / 65535.0f;

// Round to nearest (>= 0 after the clamp, so + 0.5 and truncation is nearest).
// std::max(0, v) puts NaN at 0; min/max keep the loop vectorizable.
std::uint16_t quantize(float v) { return static_cast<std::uint16_t>(std::min(std::max(0.0f, v), 1.0f) * kScale + 0.5f); }

}  // namespace

RangeCompositor::Stored RangeCompositor::store(const std::vector<PremultipliedRgba>& pixels) {
  constexpr std::size_t kHuge = std::size_t{2} << 20;
  const std::size_t values = pixels.size() * 4;
  const std::size_t bytes = (values * sizeof(std::uint16_t) + kHuge - 1) / kHuge * kHuge;
  void* memory = nullptr;
  if (posix_memalign(&memory, kHuge, bytes) != 0) throw std::bad_alloc();
  adviseHugePages(memory, bytes);
  Stored s{std::shared_ptr<std::uint16_t[]>(static_cast<std::uint16_t*>(memory), [](std::uint16_t* p) { std::free(p); }),
           values};
  std::uint16_t* out = s.values.get();
  const float* in = &pixels.front().r;
  const auto n = static_cast<std::ptrdiff_t>(values);
#pragma omp parallel for schedule(static) if (n > (1 << 20))
  for (std::ptrdiff_t i = 0; i < n; ++i) out[i] = quantize(in[i]);
  return s;
}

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
      const auto pixels = static_cast<std::ptrdiff_t>(accumulator.size());
      for (int i = mid - 1; i >= start; --i) {
        const PremultipliedRgba* layer = frontToBack[i].pixels.data();
#pragma omp parallel for schedule(static) if (pixels > (1 << 18))
        for (std::ptrdiff_t p = 0; p < pixels; ++p) accumulator[p] = over(layer[p], accumulator[p]);
        table_[static_cast<std::size_t>(h) * n_ + i] = store(accumulator);
      }
      accumulator.assign(accumulator.size(), PremultipliedRgba{});
      for (int i = mid; i < std::min(start + block, n_); ++i) {
        const PremultipliedRgba* layer = frontToBack[i].pixels.data();
#pragma omp parallel for schedule(static) if (pixels > (1 << 18))
        for (std::ptrdiff_t p = 0; p < pixels; ++p) accumulator[p] = over(accumulator[p], layer[p]);
        table_[static_cast<std::size_t>(h) * n_ + i] = store(accumulator);
      }
    }
  }
}

std::size_t RangeCompositor::tableBytes() const {
  std::size_t bytes = 0;
  for (const Stored& s : table_) bytes += s.size * sizeof(std::uint16_t);
  return bytes;
}

namespace {

// The two kernels of a query, written as plain loops over restrict pointers
// so the compiler vectorizes them (this file is built at -O3).
void expand(const std::uint16_t* __restrict a, float* __restrict out, std::size_t values) {
  for (std::size_t i = 0; i < values; ++i) out[i] = static_cast<float>(a[i]) * kInverse;
}

void overStored(const std::uint16_t* __restrict front, const std::uint16_t* __restrict back, float* __restrict out,
                std::size_t pixels) {
  for (std::size_t p = 0; p < pixels; ++p) {
    const float t = 1.0f - static_cast<float>(front[4 * p + 3]) * kInverse;
    for (int c = 0; c < 4; ++c)
      out[4 * p + c] = (static_cast<float>(front[4 * p + c]) + t * static_cast<float>(back[4 * p + c])) * kInverse;
  }
}

std::uint8_t toByte(float v) { return static_cast<std::uint8_t>(std::min(std::max(0.0f, v), 1.0f) * 255.0f + 0.5f); }

}  // namespace

std::pair<const std::uint16_t*, const std::uint16_t*> RangeCompositor::entries(int first, int last) const {
  if (first < 0 || last >= n_ || first > last)
    throw InvalidArgument(fmt::format("layer range {}..{}; expected 0 <= first <= last < {}", first, last, n_));
  if (first == last) return {table_[static_cast<std::size_t>(first)].data(), nullptr};
  // The level whose blocks put first and last in different halves; level 1's
  // halves are single layers (level 0).
  const int h = static_cast<int>(std::bit_width(static_cast<unsigned>(first ^ last)));
  if (h == 1) return {table_[static_cast<std::size_t>(first)].data(), table_[static_cast<std::size_t>(last)].data()};
  return {entry(h, first).data(), entry(h, last).data()};
}

void RangeCompositor::composite(int first, int last, RgbaImage& out) const {
  const auto [front, back] = entries(first, last);
  if (out.width != width_ || out.height != height_) out = RgbaImage(width_, height_);
  const std::size_t pixels = out.pixels.size();
  float* o = &out.pixels.front().r;
  // Rows in parallel when the caller's OpenMP allows it; one core is the measured case.
  const std::size_t chunk = 1 << 16;
#pragma omp parallel for schedule(static) if (pixels > (1u << 20))
  for (std::size_t start = 0; start < pixels; start += chunk) {
    const std::size_t n = std::min(chunk, pixels - start);
    if (back) overStored(front + 4 * start, back + 4 * start, o + 4 * start, n);
    else expand(front + 4 * start, o + 4 * start, 4 * n);
  }
}

RgbaImage RangeCompositor::composite(int first, int last) const {
  RgbaImage out;
  composite(first, last, out);
  return out;
}

std::vector<std::uint8_t> RangeCompositor::compositeRgba8(int first, int last, PremultipliedRgba background) const {
  const auto [front, back] = entries(first, last);
  const std::size_t pixels = static_cast<std::size_t>(width_) * height_;
  std::vector<std::uint8_t> out(pixels * 4);
  std::vector<float> row(4 * static_cast<std::size_t>(width_));
  for (int y = 0; y < height_; ++y) {
    const std::size_t at = static_cast<std::size_t>(y) * width_ * 4;
    if (back) overStored(front + at, back + at, row.data(), static_cast<std::size_t>(width_));
    else expand(front + at, row.data(), row.size());
    std::uint8_t* o8 = &out[at];
    if (background.a >= 1.0f) {  // opaque: straight colour is the premultiplied one
      for (int x = 0; x < width_; ++x) {
        const float* v = &row[4 * static_cast<std::size_t>(x)];
        const float t = 1.0f - v[3];
        o8[4 * x] = toByte(v[0] + t * background.r);
        o8[4 * x + 1] = toByte(v[1] + t * background.g);
        o8[4 * x + 2] = toByte(v[2] + t * background.b);
        o8[4 * x + 3] = 255;
      }
      continue;
    }
    for (int x = 0; x < width_; ++x) {
      const float* v = &row[4 * static_cast<std::size_t>(x)];
      const float t = 1.0f - v[3];
      const PremultipliedRgba c{v[0] + t * background.r, v[1] + t * background.g, v[2] + t * background.b,
                                v[3] + t * background.a};
      // Straight colour for the canvas; opaque backgrounds make it the premultiplied one.
      const float a = c.a > 0 ? c.a : 1.0f;
      std::uint8_t* o = &out[at + 4 * static_cast<std::size_t>(x)];
      o[0] = toByte(c.r / a), o[1] = toByte(c.g / a), o[2] = toByte(c.b / a), o[3] = toByte(c.a);
    }
  }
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
