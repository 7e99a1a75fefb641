// SPDX-License-Identifier: Apache-2.0
// Any contiguous range of shell layers composited with one "over" per pixel:
// a disjoint sparse table. For each level h and each layer i it holds the
// composite from i to the middle of i's block of 2^h layers; a range [l, r]
// is the left entry "over" the right entry of the level where l and r first
// fall in different halves. Memory: ceil(log2 n) x n images of 8 bytes per
// pixel (premultiplied RGBA as 16-bit integers, so a range is within
// 2/65535 of the float composite).
#pragma once

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "kiln/core/partial_plane.h"
#include "kiln/core/pixel.h"

namespace kiln::explore {

class RangeCompositor {
 public:
  // Layers front to back (the first is nearest the eye), all one size.
  explicit RangeCompositor(const std::vector<RgbaImage>& frontToBack);

  int layers() const { return n_; }
  int width() const { return width_; }
  int height() const { return height_; }
  std::size_t tableBytes() const;

  // Front-to-back layers first..last (inclusive), premultiplied.
  RgbaImage composite(int first, int last) const;
  // The same into a caller's image (reused between queries: no allocation).
  void composite(int first, int last, RgbaImage& out) const;
  // The same over `background`, as 8-bit RGBA rows (what the browser shows).
  std::vector<std::uint8_t> compositeRgba8(int first, int last, PremultipliedRgba background) const;
  // "over" operations per pixel a range costs: 0 for one layer, else 1.
  static int overPerPixel(int first, int last) { return first == last ? 0 : 1; }

 private:
  // 4 values per pixel, in memory that asks for transparent huge pages
  // (a query streams two 8-byte-per-pixel images: fewer TLB misses).
  struct Stored {
    std::shared_ptr<std::uint16_t[]> values;
    std::size_t size = 0;
    const std::uint16_t* data() const { return values.get(); }
  };
  static Stored store(const std::vector<PremultipliedRgba>& pixels);
  const Stored& entry(int level, int i) const { return table_[static_cast<std::size_t>(level) * n_ + i]; }
  // The stored images a range reads: one (back null) or front and back.
  std::pair<const std::uint16_t*, const std::uint16_t*> entries(int first, int last) const;

  int n_ = 0, levels_ = 0, width_ = 0, height_ = 0;
  std::vector<Stored> table_;  // level 0: the layers; level h >= 2: half-block composites
};

// Premultiplied box-filter reduction by an integer factor (for the browser).
RgbaImage downscale(const RgbaImage& image, int factor);

}  // namespace kiln::explore
