// SPDX-License-Identifier: Apache-2.0
#include "record_framing.h"

#include <xxhash.h>

namespace kiln::formats::detail {

std::uint64_t hashOf(const std::byte* data, std::size_t size) { return XXH3_64bits(data, size); }

const char* recordName(std::uint32_t type) {
  switch (type) {
    case 1: return "view";
    case 2: return "partial";
    case 3: return "index";
    case 4: return "team";
    default: return "unknown";
  }
}

ByteReader checkedPayload(std::span<const std::byte> record, std::uint64_t offset, RecordType expected,
                          const std::string& source, std::string_view what) {
  ByteReader head(record.data(), record.size(), offset, source);
  const auto type = head.get<std::uint32_t>("record type");
  head.get<std::uint32_t>("reserved");
  const auto payload = head.get<std::uint64_t>("payload length");
  if (type != static_cast<std::uint32_t>(expected) || payload > record.size() ||
      payload + kRecordHeaderBytes + kRecordHashBytes != record.size())
    head.fail(fmt::format("record ({}) is a {} of {} payload bytes; expected a {} record of {} bytes in all", what,
                          recordName(type), payload, recordName(static_cast<std::uint32_t>(expected)), record.size()));
  std::uint64_t stored;
  std::memcpy(&stored, record.data() + record.size() - kRecordHashBytes, 8);
  const std::uint64_t actual = hashOf(record.data(), record.size() - kRecordHashBytes);
  if (stored != actual)
    throw FormatError(fmt::format("{}: offset {}: record ({}) checksum mismatch: stored {:016x}, computed {:016x} "
                                  "(corrupted)",
                                  source, offset, what, stored, actual));
  return ByteReader(record.data() + kRecordHeaderBytes, payload, offset + kRecordHeaderBytes, source);
}

ByteReader uncheckedPayload(std::span<const std::byte> record, std::uint64_t offset, const std::string& source) {
  return ByteReader(record.data() + kRecordHeaderBytes, record.size() - kRecordHeaderBytes - kRecordHashBytes,
                    offset + kRecordHeaderBytes, source);
}

void putVec3(ByteWriter& w, Vec3 v) {
  w.put(v.x);
  w.put(v.y);
  w.put(v.z);
}

void putBox(ByteWriter& w, const Box3& b) {
  putVec3(w, b.lo);
  putVec3(w, b.hi);
}

Vec3 getVec3(ByteReader& r, std::string_view what) {
  Vec3 v;
  v.x = r.get<double>(what);
  v.y = r.get<double>(what);
  v.z = r.get<double>(what);
  return v;
}

Box3 getBox(ByteReader& r, std::string_view what) {
  Box3 b;
  b.lo = getVec3(r, what);
  b.hi = getVec3(r, what);
  return b;
}

}  // namespace kiln::formats::detail
