// SPDX-License-Identifier: Apache-2.0
// What one brick contributes to one view: premultiplied RGBA over the brick's
// screen rectangle, and the brick's world box, from which a finish job
// derives the visibility order.
#pragma once

#include <cstdint>
#include <vector>

#include "kiln/core/geometry.h"
#include "kiln/core/pixel.h"

namespace kiln {

struct PartialPlane {
  std::uint32_t viewId = 0;
  std::uint32_t brickId = 0;  // unique within one dump step (the rank, for one brick per rank)
  std::uint32_t layer = 0;    // shell layer of a layered view; 0 otherwise
  Box3 brickBox;              // world box of the cells the brick owns (ghosts excluded)
  PixelRect rect;             // where the pixels go in the full image
  std::vector<PremultipliedRgba> pixels;  // rect.width() x rect.height(), row-major, top row first

  // An empty partial is an explicit "this brick covers no pixel of this view".
  bool empty() const { return rect.empty(); }
  PremultipliedRgba& at(int x, int y) {
    return pixels[static_cast<std::size_t>(y - rect.y0) * rect.width() + (x - rect.x0)];
  }
  const PremultipliedRgba& at(int x, int y) const {
    return pixels[static_cast<std::size_t>(y - rect.y0) * rect.width() + (x - rect.x0)];
  }
  friend bool operator==(const PartialPlane&, const PartialPlane&) = default;
};

// A full-frame premultiplied image: what compositing produces.
struct RgbaImage {
  int width = 0;
  int height = 0;
  std::vector<PremultipliedRgba> pixels;  // row-major, top row first

  RgbaImage() = default;
  RgbaImage(int w, int h) : width(w), height(h), pixels(static_cast<std::size_t>(w) * h) {}
  PremultipliedRgba& at(int x, int y) { return pixels[static_cast<std::size_t>(y) * width + x]; }
  const PremultipliedRgba& at(int x, int y) const {
    return pixels[static_cast<std::size_t>(y) * width + x];
  }
};

}  // namespace kiln
