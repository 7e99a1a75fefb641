// SPDX-License-Identifier: Apache-2.0
// libFuzzer target for the dump reader: any bytes must give a DumpContents
// or a kiln::Error, never a crash, a hang or a sanitizer report.
//
// The first input byte picks what the rest is. 0: a whole dump file (the
// checksums stop almost every mutation at the framing). 1, 2, 3: the payload
// of a view, partial or team record, framed and checksummed here and placed
// in an otherwise valid file, so the record decoders, the footprint, the
// storage summary and the pixel decoder (whole, and a tile at a time as the
// finish reads it) see arbitrary payloads. Bit 2 picks the f16 SSE path.
// Built only with -DKILN_BUILD_FUZZERS=ON and clang (see kiln.sh fuzz).
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include <xxhash.h>

#include "kiln/core/error.h"
#include "kiln/formats/dump.h"
#include "pixel_codec.h"  // decodeWithoutAvx2, the test hook

namespace {

using namespace kiln::formats;

// A record as DUMP_FORMAT.md frames it: type, reserved, payload length,
// payload, XXH3-64 of everything before.
std::vector<std::byte> framed(RecordType type, const std::uint8_t* payload, std::size_t size) {
  std::vector<std::byte> r(16 + size + 8);
  const auto t = static_cast<std::uint32_t>(type);
  const std::uint32_t reserved = 0;
  const std::uint64_t length = size;
  std::memcpy(r.data(), &t, 4);
  std::memcpy(r.data() + 4, &reserved, 4);
  std::memcpy(r.data() + 8, &length, 8);
  if (size > 0) std::memcpy(r.data() + 16, payload, size);
  const std::uint64_t hash = XXH3_64bits(r.data(), 16 + size);
  std::memcpy(r.data() + 16 + size, &hash, 8);
  return r;
}

void readEverything(const std::vector<std::byte>& file) {
  const DumpReader reader(file, "fuzz input");
  for (const IndexEntry& e : reader.index()) {
    if (e.type != RecordType::Partial) continue;
    (void)reader.footprintOf(e);
    (void)reader.storageOf(e);
    (void)reader.readPartial(e);
    // The finish's path: every pixel of every tile handed over is read.
    volatile float sum = 0;  // kept, so every read is made (ASan checks each)
    reader.visitPartialTiles(e, [&](const kiln::PixelRect& tile, const kiln::PremultipliedRgba* pixels) {
      for (std::int64_t i = 0; i < tile.area(); ++i) sum = sum + pixels[i].a;
    });
  }
  (void)reader.readAll();
}

void fuzzRecord(std::uint8_t kind, const std::uint8_t* data, std::size_t size) {
  std::vector<std::uint8_t> payload(data, data + size);
  std::vector<std::vector<std::byte>> records;
  kiln::View view;
  view.width = 20;
  view.height = 12;
  records.push_back(encodeViewRecord(view));  // view 0, for partials to name
  if (kind == 1) {
    // A second view: any id but the first view's.
    if (payload.size() >= 4 && payload[0] == 0 && payload[1] == 0 && payload[2] == 0 && payload[3] == 0) payload[0] = 1;
    records.push_back(framed(RecordType::View, payload.data(), payload.size()));
  } else if (kind == 2) {
    if (payload.size() >= 4) std::memset(payload.data(), 0, 4);  // names view 0
    records.push_back(framed(RecordType::Partial, payload.data(), payload.size()));
  } else {
    records.push_back(framed(RecordType::Team, payload.data(), payload.size()));
  }
  std::vector<std::byte> file;
  try {
    file = assembleDump({0, 0, 1}, records);
  } catch (const kiln::Error&) {
    return;  // framing the assembler refuses (a payload too short to name its view)
  }
  readEverything(file);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  try {
    const std::uint8_t kind = data[0] % 4;
    // Bit 2 of the first byte takes the f16 decode's SSE path on an AVX2 machine.
    kiln::formats::detail::decodeWithoutAvx2((data[0] & 4) != 0);
    if (kind == 0) {
      std::vector<std::byte> file(size - 1);
      if (size > 1) std::memcpy(file.data(), data + 1, size - 1);
      readEverything(file);
    } else {
      fuzzRecord(kind, data + 1, size - 1);
    }
  } catch (const kiln::Error&) {
  }
  return 0;
}
