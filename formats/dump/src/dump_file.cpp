// SPDX-License-Identifier: Apache-2.0
// The file around the records: header, footer index and trailer
// (DUMP_FORMAT.md, "File layout"), and the team record.
#include "kiln/formats/dump_file.h"

#include <charconv>
#include <cstdlib>
#include <map>

#include "kiln/core/atomic_file.h"
#include "kiln/core/error.h"
#include "kiln/formats/dump_reader.h"
#include "kiln/formats/partial_record.h"
#include "kiln/formats/view_record.h"
#include "dump_layout.h"
#include "record_codecs.h"
#include "record_framing.h"

namespace kiln::formats {
namespace {

constexpr std::uint32_t kAllViews = 0xffffffffu;

}  // namespace

bool TeamStatus::lacks(std::uint32_t viewId) const {
  for (const Missing& m : missing)
    if (!m.view || *m.view == viewId) return true;
  return false;
}

namespace detail {

TeamStatus decodeTeamPayload(ByteReader& r) {
  TeamStatus t;
  t.members = r.get<std::uint32_t>("team member count");
  // One entry per member and view lost (a member missing every view has
  // one), so there may be more entries than members; each takes at least 12
  // bytes, which bounds the count by the record.
  const auto missing = r.get<std::uint32_t>("missing entry count");
  if (t.members == 0) r.fail("team of 0 members; expected at least one");
  if (missing > r.remaining() / 12)
    r.fail(fmt::format("team record claims {} missing entries in {} bytes", missing, r.remaining()));
  for (std::uint32_t i = 0; i < missing; ++i) {
    TeamStatus::Missing m;
    m.member = r.get<std::uint32_t>("missing member");
    if (m.member >= t.members) r.fail(fmt::format("missing member {} of a team of {}", m.member, t.members));
    const auto view = r.get<std::uint32_t>("missing member's view");
    if (view != kAllViews) m.view = view;
    m.reason = r.getString("missing member's reason", 1 << 16);
    t.missing.push_back(std::move(m));
  }
  if (r.remaining() != 0) r.fail(fmt::format("team record has {} unread bytes", r.remaining()));
  return t;
}

}  // namespace detail

using namespace detail;

std::vector<std::byte> encodeTeamRecord(const TeamStatus& team) {
  if (team.members == 0) throw InvalidArgument("team record: 0 members; expected at least one");
  for (const TeamStatus::Missing& m : team.missing)
    if (m.member >= team.members)
      throw InvalidArgument(fmt::format("team record: missing member {} of a team of {}", m.member, team.members));
  return makeRecord(RecordType::Team, [&](ByteWriter& w) {
    w.put(team.members);
    w.put(static_cast<std::uint32_t>(team.missing.size()));
    for (const TeamStatus::Missing& m : team.missing) {
      w.put(m.member);
      w.put(m.view.value_or(kAllViews));
      // Long reasons are cut, so one member's message cannot outgrow the record.
      w.putString(m.reason.size() > 4000 ? m.reason.substr(0, 4000) : m.reason);
    }
  });
}

std::vector<std::byte> assembleDump(const DumpHeader& header, const std::vector<std::vector<std::byte>>& records) {
  const std::string where = fmt::format("dump {} writer {}", header.dumpNumber, header.writerIndex);
  if (header.writerCount == 0 || header.writerIndex >= header.writerCount)
    throw InvalidArgument(fmt::format("{}: writer index {} of {}; expected index < count", where, header.writerIndex,
                                      header.writerCount));
  std::vector<std::byte> out;
  std::size_t recordBytes = 0;
  for (const std::vector<std::byte>& record : records) recordBytes += record.size();
  constexpr std::size_t kIndexEntryBytes = 32;
  out.reserve(kFileHeaderBytes + recordBytes + kRecordHeaderBytes + 8 + kIndexEntryBytes * records.size() +
              kRecordHashBytes + kTrailerBytes);
  ByteWriter w(out);
  w.putBytes(kMagic, sizeof kMagic);
  w.put(kDumpFormatMajor);
  w.put(kDumpFormatMinor);
  w.put(static_cast<std::uint32_t>(kFileHeaderBytes));
  w.put(header.dumpNumber);
  w.put(header.writerIndex);
  w.put(header.writerCount);
  w.put(std::uint32_t{0});  // flags
  w.put(std::uint32_t{0});  // reserved
  w.put(hashOf(out.data(), out.size()));

  std::vector<IndexEntry> index;
  std::map<std::uint32_t, bool> views;
  bool team = false;
  for (const std::vector<std::byte>& record : records) {
    const std::string source = where + " record";
    ByteReader r(record.data(), record.size(), 0, source);
    const auto type = r.get<std::uint32_t>("record type");
    r.get<std::uint32_t>("reserved");
    const auto payload = r.get<std::uint64_t>("payload length");
    if (payload > record.size() || payload + kRecordHeaderBytes + kRecordHashBytes != record.size())
      throw InvalidArgument(fmt::format("{}: record of {} bytes claims a {}-byte payload", where, record.size(), payload));
    IndexEntry e;
    e.type = static_cast<RecordType>(type);
    e.offset = out.size();
    e.length = record.size();
    ByteReader body(record.data() + kRecordHeaderBytes, payload, kRecordHeaderBytes, source);
    if (e.type == RecordType::View) {
      e.viewId = body.get<std::uint32_t>("view id");
      if (views.count(e.viewId)) throw InvalidArgument(fmt::format("{}: view {} appears twice", where, e.viewId));
      views[e.viewId] = true;
    } else if (e.type == RecordType::Partial) {
      e.viewId = body.get<std::uint32_t>("partial view id");
      e.brickId = body.get<std::uint32_t>("partial brick id");
      e.layer = body.get<std::uint32_t>("partial layer");
      if (!views.count(e.viewId))
        throw InvalidArgument(fmt::format("{}: partial of brick {} names view {}, which no earlier record defines",
                                          where, e.brickId, e.viewId));
    } else if (e.type == RecordType::Team) {
      if (team) throw InvalidArgument(fmt::format("{}: two team records; expected at most one", where));
      team = true;
    } else {
      throw InvalidArgument(fmt::format("{}: cannot assemble a record of type {}", where, type));
    }
    w.putBytes(record.data(), record.size());
    index.push_back(e);
  }

  const std::uint64_t indexOffset = out.size();
  const std::vector<std::byte> indexRecord = makeRecord(RecordType::Index, [&](ByteWriter& b) {
    b.put(static_cast<std::uint32_t>(index.size()));
    b.put(std::uint32_t{0});
    for (const IndexEntry& e : index) {
      b.put(static_cast<std::uint32_t>(e.type));
      b.put(e.viewId);
      b.put(e.brickId);
      b.put(e.layer);
      b.put(e.offset);
      b.put(e.length);
    }
  }, 8 + kIndexEntryBytes * index.size());
  w.putBytes(indexRecord.data(), indexRecord.size());
  const std::size_t trailerStart = out.size();
  w.put(indexOffset);
  w.put(static_cast<std::uint64_t>(indexRecord.size()));
  w.put(static_cast<std::uint32_t>(index.size()));
  w.put(std::uint32_t{0});
  w.put(hashOf(out.data() + trailerStart, 24));
  w.putBytes(kTrailerMagic, sizeof kTrailerMagic);
  return out;
}

std::vector<std::byte> encodeDump(const DumpContents& contents, const EncodeOptions& options) {
  std::vector<std::vector<std::byte>> records;
  std::map<std::uint32_t, const View*> views;
  for (const View& v : contents.views) {
    records.push_back(encodeViewRecord(v));
    views[v.id] = &v;
  }
  for (const PartialPlane& p : contents.partials) {
    auto it = views.find(p.viewId);
    if (it == views.end())
      throw InvalidArgument(fmt::format("dump {} writer {}: partial of brick {} names view {}, which the dump lacks",
                                        contents.header.dumpNumber, contents.header.writerIndex, p.brickId, p.viewId));
    records.push_back(encodePartialRecord(p, *it->second, options));
  }
  if (contents.team) records.push_back(encodeTeamRecord(*contents.team));
  return assembleDump(contents.header, records);
}

DumpContents decodeDump(std::span<const std::byte> bytes, const std::string& source) {
  return DumpReader(bytes, source).readAll();
}

void writeDumpFile(const std::filesystem::path& path, const DumpContents& contents, const EncodeOptions& options) {
  writeFileAtomically(path, encodeDump(contents, options));
}

DumpContents readDumpFile(const std::filesystem::path& path) { return DumpReader(path).readAll(); }

EncodeOptions withCompression(EncodeOptions options, std::string_view text) {
  const auto refuse = [&] {
    return InvalidArgument(fmt::format("dump compression '{}': expected lz4, zstd, zstd:LEVEL (-7..19) or none", text));
  };
  if (text == "lz4") {
    options.compression = PixelCompression::Lz4;
  } else if (text == "none") {
    options.compression = PixelCompression::None;
  } else if (text.starts_with("zstd")) {
    int level = 1;
    if (text.size() > 4) {
      if (text[4] != ':') throw refuse();
      const std::string_view digits = text.substr(5);
      const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), level);
      // Level 0 is zstd's "default level", not "no compression": refused to avoid the ambiguity.
      if (ec != std::errc{} || end != digits.data() + digits.size() || level < -7 || level > 19 || level == 0)
        throw refuse();
    }
    options.compression = PixelCompression::Zstd;
    options.zstdLevel = level;
  } else {
    throw refuse();
  }
  return options;
}

std::string compressionName(const EncodeOptions& options) {
  switch (options.compression) {
    case PixelCompression::None: return "none";
    case PixelCompression::Lz4: return "lz4";
    case PixelCompression::Zstd: return fmt::format("zstd:{}", options.zstdLevel);
  }
  return "unknown";
}

EncodeOptions chooseCompression(std::string_view text) {
  if (!text.empty()) return withCompression({}, text);
  const char* variable = std::getenv("KILN_DUMP_COMPRESSION");
  if (!variable || !*variable) return {};
  try {
    return withCompression({}, variable);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(fmt::format("KILN_DUMP_COMPRESSION: {}", e.what()));
  }
}

}  // namespace kiln::formats
