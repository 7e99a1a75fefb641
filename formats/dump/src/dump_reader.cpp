// SPDX-License-Identifier: Apache-2.0
#include "kiln/formats/dump_reader.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "dump_layout.h"
#include "kiln/core/error.h"
#include "kiln/formats/view_record.h"
#include "pixel_codec.h"
#include "record_codecs.h"
#include "record_framing.h"

namespace kiln::formats {
namespace {

using namespace detail;

[[noreturn]] void failIo(const std::filesystem::path& path, const std::string& what, int err) {
  throw IoError(fmt::format("{}: {}: {}", path.string(), what, std::strerror(err)));
}

std::string partialName(const IndexEntry& e) {
  return fmt::format("partial of brick {}, view {}, layer {}", e.brickId, e.viewId, e.layer);
}

}  // namespace

DumpReader::DumpReader(const std::filesystem::path& path) : source_(path.string()) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) failIo(path, "cannot open dump", errno);
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    failIo(path, "cannot stat dump", err);
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    throw IoError(fmt::format("{}: not a dump file: {}; expected a *.kiln file", path.string(),
                              S_ISDIR(st.st_mode) ? "a folder" : "not a regular file"));
  }
  mappingLength_ = static_cast<std::size_t>(st.st_size);
  if (mappingLength_ > 0) {
    mapping_ = ::mmap(nullptr, mappingLength_, PROT_READ, MAP_PRIVATE, fd, 0);
    if (mapping_ == MAP_FAILED) {
      const int err = errno;
      mapping_ = nullptr;
      ::close(fd);
      failIo(path, "cannot map dump", err);
    }
  }
  ::close(fd);
  bytes_ = {static_cast<const std::byte*>(mapping_), mappingLength_};
  try {
    open();
  } catch (...) {
    if (mapping_) ::munmap(mapping_, mappingLength_);
    throw;
  }
}

DumpReader::DumpReader(std::span<const std::byte> bytes, std::string source)
    : source_(std::move(source)), bytes_(bytes) {
  open();
}

DumpReader::~DumpReader() {
  if (mapping_) ::munmap(mapping_, mappingLength_);
}

std::span<const std::byte> DumpReader::recordBytes(const IndexEntry& e) const {
  return bytes_.subspan(static_cast<std::size_t>(e.offset), static_cast<std::size_t>(e.length));
}

void DumpReader::open() {
  const std::string& src = source_;
  if (bytes_.size() < kFileHeaderBytes + kTrailerBytes) {
    if (bytes_.size() >= sizeof kMagic && std::memcmp(bytes_.data(), kMagic, sizeof kMagic) != 0)
      throw FormatError(fmt::format("{}: offset 0: not a kiln dump (magic is not 'KILNDUMP')", src));
    throw FormatError(fmt::format("{}: {} bytes is shorter than any kiln dump ({} bytes at least; truncated?)", src,
                                  bytes_.size(), kFileHeaderBytes + kTrailerBytes));
  }
  ByteReader h(bytes_.data(), kFileHeaderBytes, 0, src);
  if (std::memcmp(h.getBytes(sizeof kMagic, "magic"), kMagic, sizeof kMagic) != 0)
    throw FormatError(fmt::format("{}: offset 0: not a kiln dump (magic is not 'KILNDUMP')", src));
  const auto major = h.get<std::uint16_t>("format major version");
  const auto minor = h.get<std::uint16_t>("format minor version");
  if (major != kDumpFormatMajor)
    throw FormatError(fmt::format("{}: dump format {}.{}; this build reads {}.x{}", src, major, minor, kDumpFormatMajor,
                                  major > kDumpFormatMajor ? " (a newer kiln wrote it: upgrade kiln)" : ""));
  formatMinor_ = minor;
  const auto headerBytes = h.get<std::uint32_t>("header length");
  if (headerBytes != kFileHeaderBytes)
    h.fail(fmt::format("header length {}; expected {}", headerBytes, kFileHeaderBytes));
  header_.dumpNumber = h.get<std::uint64_t>("dump number");
  header_.writerIndex = h.get<std::uint32_t>("writer index");
  header_.writerCount = h.get<std::uint32_t>("writer count");
  h.get<std::uint32_t>("flags");
  h.get<std::uint32_t>("reserved");
  if (h.get<std::uint64_t>("header checksum") != hashOf(bytes_.data(), kFileHeaderBytes - 8))
    throw FormatError(fmt::format("{}: offset 0: file header checksum mismatch (corrupted header)", src));
  if (header_.writerCount == 0 || header_.writerIndex >= header_.writerCount)
    throw FormatError(fmt::format("{}: writer index {} of {}; expected index < count", src, header_.writerIndex,
                                  header_.writerCount));

  // The trailer locates the index.
  const std::size_t trailerAt = bytes_.size() - kTrailerBytes;
  ByteReader t(bytes_.data() + trailerAt, kTrailerBytes, trailerAt, src);
  const auto indexOffset = t.get<std::uint64_t>("index offset");
  const auto indexLength = t.get<std::uint64_t>("index length");
  const auto records = t.get<std::uint32_t>("record count");
  t.get<std::uint32_t>("reserved");
  const auto trailerHash = t.get<std::uint64_t>("trailer checksum");
  if (std::memcmp(t.getBytes(sizeof kTrailerMagic, "trailer magic"), kTrailerMagic, sizeof kTrailerMagic) != 0)
    throw FormatError(fmt::format("{}: offset {}: no 'KILNEND1' trailer at the end of the file (truncated?)", src,
                                  trailerAt));
  if (trailerHash != hashOf(bytes_.data() + trailerAt, 24))
    throw FormatError(fmt::format("{}: offset {}: trailer checksum mismatch (corrupted)", src, trailerAt));
  if (indexOffset < kFileHeaderBytes || indexOffset > trailerAt || indexLength != trailerAt - indexOffset)
    throw FormatError(fmt::format("{}: offset {}: trailer puts the index at {} (+{}), outside the file", src, trailerAt,
                                  indexOffset, indexLength));

  // The index record, checksummed, describing contiguous records from the header to itself.
  ByteReader ir = checkedPayload(bytes_.subspan(indexOffset, indexLength), indexOffset, RecordType::Index, src, "index");
  const auto count = ir.get<std::uint32_t>("index entry count");
  ir.get<std::uint32_t>("reserved");
  if (count != records || static_cast<std::uint64_t>(count) * kIndexEntryBytes + 8 != ir.remaining() + 8)
    ir.fail(fmt::format("index holds {} entries in {} bytes; the trailer says {} records", count, ir.remaining() + 8,
                        records));
  std::uint64_t expectedOffset = kFileHeaderBytes;
  index_.reserve(count);
  bool teamSeen = false;
  for (std::uint32_t i = 0; i < count; ++i) {
    IndexEntry e;
    const auto type = ir.get<std::uint32_t>("index entry type");
    if (type != 1 && type != 2 && type != 4)
      ir.fail(fmt::format("index entry {} has record type {}; expected 1 (view), 2 (partial) or 4 (team)", i, type));
    e.type = static_cast<RecordType>(type);
    e.viewId = ir.get<std::uint32_t>("index view id");
    e.brickId = ir.get<std::uint32_t>("index brick id");
    e.layer = ir.get<std::uint32_t>("index layer");
    e.offset = ir.get<std::uint64_t>("index offset");
    e.length = ir.get<std::uint64_t>("index length");
    if (e.offset != expectedOffset || e.length < kRecordHeaderBytes + kRecordHashBytes || e.length > indexOffset - e.offset)
      ir.fail(fmt::format("index entry {} puts a record at {} (+{}); expected one at {} inside the records", i,
                          e.offset, e.length, expectedOffset));
    if (e.type == RecordType::Team) {
      if (teamSeen) ir.fail("two team records; expected at most one");
      teamSeen = true;
    }
    expectedOffset = e.offset + e.length;
    index_.push_back(e);
  }
  if (expectedOffset != indexOffset)
    ir.fail(fmt::format("records end at {} but the index starts at {}", expectedOffset, indexOffset));
  checked_ = std::make_unique<std::atomic<bool>[]>(index_.size());

  // View and team records are small: decode them all now.
  for (const IndexEntry& e : index_) {
    if (e.type == RecordType::Team) {
      ByteReader body = checkedPayload(recordBytes(e), e.offset, RecordType::Team, src, "team");
      team_ = decodeTeamPayload(body);
      continue;
    }
    if (e.type != RecordType::View) continue;
    View v = decodeViewRecord(recordBytes(e), src, e.offset);
    if (v.id != e.viewId)
      throw FormatError(
          fmt::format("{}: offset {}: view record has id {}; the index says {}", src, e.offset, v.id, e.viewId));
    for (const View& seen : views_)
      if (seen.id == v.id) throw FormatError(fmt::format("{}: offset {}: view {} appears twice", src, e.offset, v.id));
    views_.push_back(std::move(v));
  }
}

void DumpReader::checkRecord(const IndexEntry& e, std::string_view what) const {
  // The entry is one of index_ (index() hands out references), or a copy: found by offset.
  std::size_t i = static_cast<std::size_t>(&e - index_.data());
  if (&e < index_.data() || i >= index_.size()) {
    const auto it = std::lower_bound(index_.begin(), index_.end(), e.offset,
                                     [](const IndexEntry& x, std::uint64_t offset) { return x.offset < offset; });
    if (it == index_.end() || it->offset != e.offset || it->length != e.length)
      throw FormatError(fmt::format("{}: offset {}: no record of the index starts here", source_, e.offset));
    i = static_cast<std::size_t>(it - index_.begin());
  }
  if (checked_[i].load(std::memory_order_acquire)) return;
  checkedPayload(recordBytes(index_[i]), index_[i].offset, index_[i].type, source_, what);
  checked_[i].store(true, std::memory_order_release);
}

PartialFootprint DumpReader::footprintOf(const IndexEntry& e) const {
  if (e.type != RecordType::Partial)
    throw FormatError(fmt::format("{}: offset {}: index entry is not a partial", source_, e.offset));
  checkRecord(e, partialName(e));
  ByteReader r = uncheckedPayload(recordBytes(e), e.offset, source_);
  const PartialPrefix pre = decodePartialPrefix(r);
  if (pre.viewId != e.viewId || pre.brickId != e.brickId || pre.layer != e.layer)
    r.fail(fmt::format("partial is brick {} view {} layer {}; the index says brick {} view {} layer {}", pre.brickId,
                       pre.viewId, pre.layer, e.brickId, e.viewId, e.layer));
  auto view = std::find_if(views_.begin(), views_.end(), [&](const View& v) { return v.id == pre.viewId; });
  if (view == views_.end()) r.fail(fmt::format("partial names view {}, which the dump lacks", pre.viewId));
  const PixelRect& rc = pre.rect;
  if (!rc.empty() && (rc.x0 < 0 || rc.y0 < 0 || rc.x1 > view->width || rc.y1 > view->height))
    r.fail(fmt::format("partial of brick {}: rect {} lies outside the {}x{} image of view {}", pre.brickId, toString(rc),
                       view->width, view->height, view->id));
  if (pre.layer >= layerCount(*view))
    r.fail(fmt::format("partial of brick {}: layer {}; view {} has {} layers", pre.brickId, pre.layer, view->id,
                       layerCount(*view)));
  // Visibility order sorts by the boxes: a NaN would make the order (and the image) arbitrary.
  const Box3& box = pre.brickBox;
  for (int a = 0; a < 3; ++a)
    if (std::isnan(box.lo[a]) || std::isnan(box.hi[a]) || !(box.lo[a] <= box.hi[a]))
      r.fail(fmt::format("partial of brick {}: brick box {}; expected low <= high and no NaN", pre.brickId,
                         toString(box)));
  return {pre.brickBox, pre.rect};
}

PartialPlane DumpReader::readPartial(const IndexEntry& e) const {
  PartialPlane p;
  readPartialInto(e, p);
  return p;
}

void DumpReader::readPartialInto(const IndexEntry& e, PartialPlane& p) const { decodePartial(e, p, nullptr); }

void DumpReader::visitPartialTiles(const IndexEntry& e, const PartialTileVisitor& visit) const {
  PartialPlane header;  // identity and rectangle only; the pixels go to `visit`
  decodePartial(e, header, &visit);
}

void DumpReader::decodePartial(const IndexEntry& e, PartialPlane& p, const PartialTileVisitor* visit) const {
  footprintOf(e);  // framing, checksum, identity and rectangle
  ByteReader r = uncheckedPayload(recordBytes(e), e.offset, source_);
  const PartialPrefix pre = decodePartialPrefix(r);
  const View& view = *std::find_if(views_.begin(), views_.end(), [&](const View& v) { return v.id == pre.viewId; });
  if (pre.precision != view.precision)
    r.fail(fmt::format("partial stored as {}; view {} says {}", toString(pre.precision), view.id, toString(view.precision)));
  const auto mask = r.getSpan(pre.maskBytes, "tile mask");
  const auto data = r.getSpan(pre.dataBytes, "pixel data");
  if (r.remaining() != 0) r.fail(fmt::format("partial record has {} unread bytes", r.remaining()));

  p.viewId = pre.viewId;
  p.brickId = pre.brickId;
  p.layer = pre.layer;
  p.brickBox = pre.brickBox;
  p.rect = pre.rect;
  const std::string problem = decodePixels(
      p, pre.precision, pre.tileSize, {reinterpret_cast<const std::uint8_t*>(mask.data()), mask.size()},
      pre.tilesStored, pre.rawBytes, pre.compression, data, visit);
  if (!problem.empty())
    throw FormatError(fmt::format("{}: offset {}: {}: {}", source_, e.offset, partialName(e), problem));
}

PartialStorage DumpReader::storageOf(const IndexEntry& e) const {
  footprintOf(e);
  ByteReader r = uncheckedPayload(recordBytes(e), e.offset, source_);
  const PartialPrefix pre = decodePartialPrefix(r);
  return {pre.precision, tileCount(pre.rect, pre.tileSize), pre.tilesStored, pre.compression, pre.dataBytes};
}

void DumpReader::releasePages(const IndexEntry& e) const {
  if (!mapping_) return;  // the caller's buffer: not ours to drop
  std::uint64_t from = 0, to = 0;
  {
    std::lock_guard lock(releaseMutex_);
    if (releaseTo_ == releaseFrom_) releaseFrom_ = e.offset, releaseTo_ = e.offset + e.length;
    releaseFrom_ = std::min(releaseFrom_, e.offset), releaseTo_ = std::max(releaseTo_, e.offset + e.length);
    if (releaseTo_ - releaseFrom_ < kReleaseBatch) return;
    from = releaseFrom_, to = releaseTo_;
    releaseFrom_ = releaseTo_ = 0;
  }
  const auto page = static_cast<std::uintptr_t>(::sysconf(_SC_PAGESIZE));
  const auto begin = reinterpret_cast<std::uintptr_t>(bytes_.data() + from);
  const auto end = reinterpret_cast<std::uintptr_t>(bytes_.data() + to);
  const std::uintptr_t first = begin & ~(page - 1), last = (end + page - 1) & ~(page - 1);
  const auto mapEnd = reinterpret_cast<std::uintptr_t>(mapping_) + mappingLength_;
  ::madvise(reinterpret_cast<void*>(first), std::min(last, (mapEnd + page - 1) & ~(page - 1)) - first, MADV_DONTNEED);
}

std::vector<PartialPlane> DumpReader::readPartials(std::uint32_t viewId) const {
  std::vector<PartialPlane> out;
  for (const IndexEntry& e : index_)
    if (e.type == RecordType::Partial && e.viewId == viewId) out.push_back(readPartial(e));
  return out;
}

void DumpReader::verify() const { (void)readAll(); }

DumpContents DumpReader::readAll() const {
  DumpContents c;
  c.header = header_;
  c.views = views_;
  c.team = team_;
  for (const IndexEntry& e : index_)
    if (e.type == RecordType::Partial) c.partials.push_back(readPartial(e));
  return c;
}

}  // namespace kiln::formats
