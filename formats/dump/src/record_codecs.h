// SPDX-License-Identifier: Apache-2.0
// Payload decoders the reader shares with the record encoders. Private to kiln_dump.
#pragma once

#include <cstdint>
#include <string>

#include "byte_stream.h"
#include "kiln/core/view.h"
#include "kiln/formats/dump_file.h"

namespace kiln::formats::detail {

// The fields of a view record's payload (no validation).
View decodeViewPayload(ByteReader& r);

// The fixed-size start of a partial payload.
struct PartialPrefix {
  std::uint32_t viewId = 0, brickId = 0, layer = 0;
  Box3 brickBox;
  PixelRect rect;
  PixelPrecision precision = PixelPrecision::F16;
  PixelCompression compression = PixelCompression::None;
  int tileSize = 16;
  std::uint32_t tilesStored = 0;
  std::uint64_t maskBytes = 0, rawBytes = 0, dataBytes = 0;
};
PartialPrefix decodePartialPrefix(ByteReader& r);

TeamStatus decodeTeamPayload(ByteReader& r);


}  // namespace kiln::formats::detail
