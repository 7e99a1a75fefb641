// SPDX-License-Identifier: Apache-2.0
// Record framing of the dump container (DUMP_FORMAT.md, "Records"): a
// 16-byte header (type, reserved, payload length), the payload, and an
// XXH3-64 of header + payload. Private to kiln_dump.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "byte_stream.h"
#include "kiln/core/geometry.h"
#include "kiln/formats/dump_file.h"

namespace kiln::formats::detail {

inline constexpr std::size_t kRecordHeaderBytes = 16;
inline constexpr std::size_t kRecordHashBytes = 8;

std::uint64_t hashOf(const std::byte* data, std::size_t size);
const char* recordName(std::uint32_t type);

// A record: header, payload written by `body`, checksum. `payloadBytes`:
// what the payload will about take (one allocation where it is right).
template <class Body>
std::vector<std::byte> makeRecord(RecordType type, Body&& body, std::size_t payloadBytes = 0) {
  std::vector<std::byte> out;
  // At least 256 bytes: also keeps GCC 12 from a -Wstringop-overflow false positive.
  out.reserve(std::max<std::size_t>(256, kRecordHeaderBytes + payloadBytes + kRecordHashBytes));
  ByteWriter w(out);
  w.put(static_cast<std::uint32_t>(type));
  w.put(std::uint32_t{0});
  w.put(std::uint64_t{0});  // payload length, patched below
  body(w);
  w.patch(8, static_cast<std::uint64_t>(out.size() - kRecordHeaderBytes));
  w.put(hashOf(out.data(), out.size()));
  return out;
}

// Checks a whole record's framing (type, length) and checksum, then returns
// a reader over its payload. `record` starts at file offset `offset` of
// `source`; `what` names the record in messages ("partial of brick 3, view 0").
ByteReader checkedPayload(std::span<const std::byte> record, std::uint64_t offset, RecordType expected,
                          const std::string& source, std::string_view what);

// A reader over a record's payload, without checking the checksum (for
// records whose checksum was checked before).
ByteReader uncheckedPayload(std::span<const std::byte> record, std::uint64_t offset, const std::string& source);

void putVec3(ByteWriter& w, Vec3 v);
void putBox(ByteWriter& w, const Box3& b);
Vec3 getVec3(ByteReader& r, std::string_view what);
Box3 getBox(ByteReader& r, std::string_view what);

}  // namespace kiln::formats::detail
