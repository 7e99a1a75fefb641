// SPDX-License-Identifier: Apache-2.0
// Compact partial-plane pixels: quantized to the view's precision, fully
// transparent tiles dropped, channels split into planes, delta-coded and
// byte-shuffled (so smooth images become long runs of small bytes), then LZ4
// or zstd.
// Lossless at the chosen precision. Private to kiln_dump.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "kiln/core/partial_plane.h"
#include "kiln/core/view.h"
#include "kiln/formats/dump_file.h"
#include "kiln/formats/partial_record.h"

namespace kiln::formats::detail {

struct EncodedPixels {
  std::vector<std::uint8_t> tileMask;  // bit t set: tile t is stored
  std::uint32_t tilesTotal = 0;
  std::uint32_t tilesStored = 0;
  std::uint64_t rawBytes = 0;          // pixel bytes before compression
  PixelCompression compression = PixelCompression::None;  // None where compressing saved nothing
  std::span<const std::byte> data;     // what the file holds (in `storage`)
  std::unique_ptr<std::byte[]> storage;
};

std::size_t bytesPerChannel(PixelPrecision precision);
std::uint32_t tileCount(const PixelRect& rect, int tileSize);

EncodedPixels encodePixels(const PartialPlane& partial, PixelPrecision precision, const EncodeOptions& options);

// Fills partial.pixels (sized to partial.rect). Throws FormatError via
// `fail(message)` semantics: returns an empty string on success, otherwise
// what is wrong (the caller adds file and offset).
// With `visit`, partial.pixels is left alone: each stored tile is decoded
// into a small buffer and handed to `visit` in storage order (a NaN in a
// tile stops the visits there and is the returned error).
std::string decodePixels(PartialPlane& partial, PixelPrecision precision, int tileSize,
                         std::span<const std::uint8_t> tileMask, std::uint32_t tilesStored, std::uint64_t rawBytes,
                         PixelCompression compression, std::span<const std::byte> data,
                         const PartialTileVisitor* visit = nullptr);

// Test hook: true makes the f16 decode take its SSE2 path on an AVX2 CPU,
// so one machine's tests cover both.
void decodeWithoutAvx2(bool without);

}  // namespace kiln::formats::detail
