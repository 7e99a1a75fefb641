// SPDX-License-Identifier: Apache-2.0
// The partial record: one brick's premultiplied pixels for one view and
// layer, stored at the view's precision (DUMP_FORMAT.md, "Partial record").
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "kiln/core/partial_plane.h"
#include "kiln/core/view.h"
#include "kiln/formats/dump_file.h"

namespace kiln::formats {

// The partial's pixels are stored in `view.precision`. Validates the partial
// against the view (rect inside the image, pixel count); throws InvalidArgument.
std::vector<std::byte> encodePartialRecord(const PartialPlane& partial, const View& view, const EncodeOptions& options);

// What a partial record costs on disk, for `kiln dump info`.
struct PartialStorage {
  PixelPrecision precision = PixelPrecision::F16;
  std::uint32_t tilesTotal = 0;
  std::uint32_t tilesStored = 0;  // the others are fully transparent
  PixelCompression compression = PixelCompression::None;
  std::uint64_t storedBytes = 0;  // pixel bytes in the file
};

// One stored tile of a partial as it is decoded: where it lies in the image
// and its pixels, row-major, rect.width() to a row (valid during the call).
// Tiles the writer dropped (every pixel transparent) are not visited.
using PartialTileVisitor = std::function<void(const PixelRect& rect, const PremultipliedRgba* pixels)>;

// Where a partial lands, known before its pixels are decoded.
struct PartialFootprint {
  Box3 brickBox;
  PixelRect rect;
};

}  // namespace kiln::formats
