// SPDX-License-Identifier: Apache-2.0
// Dump container v1: record encoders, the assembler, and the verifying,
// memory-mapped reader. The layout is specified in formats/dump/DUMP_FORMAT.md.
#include "kiln/formats/dump.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <map>

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <xxhash.h>

#include "byte_stream.h"
#include "kiln/core/error.h"
#include "pixel_codec.h"

namespace kiln::formats {
namespace {

using detail::ByteReader;
using detail::ByteWriter;

constexpr char kMagic[8] = {'K', 'I', 'L', 'N', 'D', 'U', 'M', 'P'};
constexpr char kTrailerMagic[8] = {'K', 'I', 'L', 'N', 'E', 'N', 'D', '1'};
constexpr std::size_t kFileHeaderBytes = 48;
constexpr std::size_t kRecordHeaderBytes = 16;
constexpr std::size_t kRecordHashBytes = 8;
constexpr std::size_t kTrailerBytes = 40;
constexpr std::size_t kIndexEntryBytes = 32;
constexpr std::uint8_t kNoCompression = 0, kZstd = 1;

std::uint64_t hashOf(const std::byte* data, std::size_t size) { return XXH3_64bits(data, size); }

const char* recordName(std::uint32_t type) {
  switch (type) {
    case 1: return "view";
    case 2: return "partial";
    case 3: return "index";
    default: return "unknown";
  }
}

// ---- encoding ---------------------------------------------------------------

void putVec3(ByteWriter& w, Vec3 v) {
  w.put(v.x);
  w.put(v.y);
  w.put(v.z);
}
void putBox(ByteWriter& w, const Box3& b) {
  putVec3(w, b.lo);
  putVec3(w, b.hi);
}

// A record: header, payload written by `body`, XXH3-64 of header + payload.
template <class Body>
std::vector<std::byte> makeRecord(RecordType type, Body&& body) {
  std::vector<std::byte> out;
  ByteWriter w(out);
  w.put(static_cast<std::uint32_t>(type));
  w.put(std::uint32_t{0});
  w.put(std::uint64_t{0});  // payload length, patched below
  body(w);
  w.patch(8, static_cast<std::uint64_t>(out.size() - kRecordHeaderBytes));
  w.put(hashOf(out.data(), out.size()));
  return out;
}

void checkPartialAgainstView(const PartialPlane& p, const View& v, const std::string& where) {
  const PixelRect& r = p.rect;
  if (!r.empty() && (r.x0 < 0 || r.y0 < 0 || r.x1 > v.width || r.y1 > v.height))
    throw FormatError(fmt::format("{}: partial of brick {} for view {}: rect {} lies outside the {}x{} image", where,
                                  p.brickId, p.viewId, toString(r), v.width, v.height));
  if (p.pixels.size() != static_cast<std::size_t>(r.area()))
    throw FormatError(fmt::format("{}: partial of brick {} for view {}: {} pixels for rect {}; expected {}", where,
                                  p.brickId, p.viewId, p.pixels.size(), toString(r), r.area()));
}

// ---- decoding ---------------------------------------------------------------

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

View decodeView(ByteReader& r) {
  View v;
  v.id = r.get<std::uint32_t>("view id");
  v.name = r.getString("view name");
  v.renderer = r.getString("view renderer");
  const auto projection = r.get<std::uint8_t>("camera projection");
  if (projection > 5) r.fail(fmt::format("camera projection {}; expected 0..5", projection));
  v.camera.projection = static_cast<Projection>(projection);
  v.camera.eye = getVec3(r, "camera eye");
  v.camera.lookAt = getVec3(r, "camera lookAt");
  v.camera.up = getVec3(r, "camera up");
  v.camera.verticalFovDegrees = r.get<double>("camera fov");
  v.camera.orthoHeight = r.get<double>("camera orthoHeight");
  v.width = r.get<std::int32_t>("image width");
  v.height = r.get<std::int32_t>("image height");
  v.step = r.get<double>("step");
  v.opacityUnitLength = r.get<double>("opacityUnitLength");
  v.nearDistance = r.get<double>("near");
  v.farDistance = r.get<double>("far");
  v.clipBox = getBox(r, "clip box");
  v.earlyTermination = r.get<double>("earlyTermination");
  v.background = r.get<PremultipliedRgba>("background");
  const auto precision = r.get<std::uint8_t>("pixel precision");
  if (precision > 3) r.fail(fmt::format("pixel precision {}; expected 0..3 (u8, u16, f16, f32)", precision));
  v.precision = static_cast<PixelPrecision>(precision);
  const auto halfSpaces = r.get<std::uint32_t>("half-space count");
  if (halfSpaces > 64) r.fail(fmt::format("{} half-spaces; expected at most 64", halfSpaces));
  for (std::uint32_t i = 0; i < halfSpaces; ++i) {
    HalfSpace h;
    h.normal = getVec3(r, "half-space normal");
    h.point = getVec3(r, "half-space point");
    v.halfSpaces.push_back(h);
  }
  v.sphereClip.centre = getVec3(r, "sphere clip centre");
  v.sphereClip.innerRadius = r.get<double>("sphere clip inner radius");
  v.sphereClip.outerRadius = r.get<double>("sphere clip outer radius");
  const auto radii = r.get<std::uint32_t>("shell radius count");
  if (radii > 65536) r.fail(fmt::format("{} shell radii; expected at most 65536", radii));
  for (std::uint32_t i = 0; i < radii; ++i) v.shellRadii.push_back(r.get<double>("shell radius"));
  // Format 1.1 appended the output-name pattern; a 1.0 record ends here.
  if (r.remaining() > 0) v.outputPattern = r.getString("output pattern");
  // Format 1.2 appended accuracy and effects; older records keep the defaults.
  if (r.remaining() > 0) {
    const auto reconstruction = r.get<std::uint8_t>("reconstruction");
    if (reconstruction > 2) r.fail(fmt::format("reconstruction {}; expected 0..2", reconstruction));
    v.reconstruction = static_cast<Reconstruction>(reconstruction);
    v.opacityCorrection = r.get<std::uint8_t>("opacity correction") != 0;
    const auto flags = r.get<std::uint8_t>("effect flags");
    Effects& e = v.effects;
    e.shading = flags & 1, e.headlight = flags & 2, e.maximumIntensity = flags & 4;
    e.lightDirection = getVec3(r, "light direction");
    for (float* f : {&e.ambient, &e.diffuse, &e.specular, &e.shininess, &e.depthCue}) *f = r.get<float>("effect parameter");
    e.cueNear = r.get<double>("depth cue near");
    e.cueFar = r.get<double>("depth cue far");
    e.highlightWidth = r.get<double>("highlight width");
    e.highlight = r.get<PremultipliedRgba>("highlight colour");
  }
  return v;
}

// The fixed-size start of a partial payload.
struct PartialPrefix {
  std::uint32_t viewId, brickId, layer;
  Box3 brickBox;
  PixelRect rect;
  PixelPrecision precision;
  bool compressed;
  int tileSize;
  std::uint32_t tilesStored;
  std::uint64_t maskBytes, rawBytes, dataBytes;
};

PartialPrefix decodePartialPrefix(ByteReader& r) {
  PartialPrefix p{};
  p.viewId = r.get<std::uint32_t>("partial view id");
  p.brickId = r.get<std::uint32_t>("partial brick id");
  p.layer = r.get<std::uint32_t>("partial layer");
  r.get<std::uint32_t>("reserved");
  p.brickBox = getBox(r, "partial brick box");
  p.rect.x0 = r.get<std::int32_t>("partial rect");
  p.rect.y0 = r.get<std::int32_t>("partial rect");
  p.rect.x1 = r.get<std::int32_t>("partial rect");
  p.rect.y1 = r.get<std::int32_t>("partial rect");
  if (p.rect.empty()) p.rect = {};
  const auto precision = r.get<std::uint8_t>("pixel precision");
  const auto compression = r.get<std::uint8_t>("compression");
  p.tileSize = r.get<std::uint16_t>("tile size");
  if (precision > 3) r.fail(fmt::format("pixel precision {}; expected 0..3 (u8, u16, f16, f32)", precision));
  if (compression > kZstd) r.fail(fmt::format("compression {}; this build reads 0 (none) and 1 (zstd)", compression));
  if (p.tileSize < 1) r.fail("tile size 0; expected at least 1");
  p.precision = static_cast<PixelPrecision>(precision);
  p.compressed = compression == kZstd;
  p.tilesStored = r.get<std::uint32_t>("stored tile count");
  p.maskBytes = r.get<std::uint64_t>("tile mask length");
  p.rawBytes = r.get<std::uint64_t>("raw pixel length");
  p.dataBytes = r.get<std::uint64_t>("stored pixel length");
  return p;
}

[[noreturn]] void failIo(const std::filesystem::path& path, const std::string& what, int err) {
  throw IoError(fmt::format("{}: {}: {}", path.string(), what, std::strerror(err)));
}

}  // namespace

std::vector<std::byte> encodeViewRecord(const View& v) {
  validate(v);
  return makeRecord(RecordType::View, [&](ByteWriter& w) {
    w.put(v.id);
    w.putString(v.name);
    w.putString(v.renderer);
    w.put(static_cast<std::uint8_t>(v.camera.projection));
    putVec3(w, v.camera.eye);
    putVec3(w, v.camera.lookAt);
    putVec3(w, v.camera.up);
    w.put(v.camera.verticalFovDegrees);
    w.put(v.camera.orthoHeight);
    w.put(static_cast<std::int32_t>(v.width));
    w.put(static_cast<std::int32_t>(v.height));
    w.put(v.step);
    w.put(v.opacityUnitLength);
    w.put(v.nearDistance);
    w.put(v.farDistance);
    putBox(w, v.clipBox);
    w.put(v.earlyTermination);
    w.put(v.background);
    w.put(static_cast<std::uint8_t>(v.precision));
    w.put(static_cast<std::uint32_t>(v.halfSpaces.size()));
    for (const HalfSpace& h : v.halfSpaces) {
      putVec3(w, h.normal);
      putVec3(w, h.point);
    }
    putVec3(w, v.sphereClip.centre);
    w.put(v.sphereClip.innerRadius);
    w.put(v.sphereClip.outerRadius);
    w.put(static_cast<std::uint32_t>(v.shellRadii.size()));
    for (double radius : v.shellRadii) w.put(radius);
    w.putString(v.outputPattern);
    // Format 1.2: reconstruction, opacity correction, effects.
    const Effects& e = v.effects;
    w.put(static_cast<std::uint8_t>(v.reconstruction));
    w.put(static_cast<std::uint8_t>(v.opacityCorrection));
    w.put(static_cast<std::uint8_t>((e.shading ? 1 : 0) | (e.headlight ? 2 : 0) | (e.maximumIntensity ? 4 : 0)));
    putVec3(w, e.lightDirection);
    for (float f : {e.ambient, e.diffuse, e.specular, e.shininess, e.depthCue}) w.put(f);
    w.put(e.cueNear);
    w.put(e.cueFar);
    w.put(e.highlightWidth);
    w.put(e.highlight);
  });
}

std::vector<std::byte> encodePartialRecord(const PartialPlane& p, const View& view, const EncodeOptions& options) {
  if (p.viewId != view.id)
    throw InvalidArgument(fmt::format("partial of brick {}: view id {} is not view {}", p.brickId, p.viewId, view.id));
  if (options.tileSize < 1 || options.tileSize > 4096)
    throw InvalidArgument(fmt::format("dump tile size {}; expected 1..4096", options.tileSize));
  checkPartialAgainstView(p, view, fmt::format("view {} '{}'", view.id, view.name));
  const detail::EncodedPixels pixels = detail::encodePixels(p, view.precision, options.tileSize, options.zstdLevel);
  return makeRecord(RecordType::Partial, [&](ByteWriter& w) {
    w.put(p.viewId);
    w.put(p.brickId);
    w.put(p.layer);
    w.put(std::uint32_t{0});
    putBox(w, p.brickBox);
    const PixelRect r = p.rect.empty() ? PixelRect{} : p.rect;
    w.put(static_cast<std::int32_t>(r.x0));
    w.put(static_cast<std::int32_t>(r.y0));
    w.put(static_cast<std::int32_t>(r.x1));
    w.put(static_cast<std::int32_t>(r.y1));
    w.put(static_cast<std::uint8_t>(view.precision));
    w.put(pixels.compressed ? kZstd : kNoCompression);
    w.put(static_cast<std::uint16_t>(options.tileSize));
    w.put(pixels.tilesStored);
    w.put(static_cast<std::uint64_t>(pixels.tileMask.size()));
    w.put(pixels.rawBytes);
    w.put(static_cast<std::uint64_t>(pixels.data.size()));
    w.putBytes(pixels.tileMask.data(), pixels.tileMask.size());
    w.putBytes(pixels.data.data(), pixels.data.size());
  });
}

std::vector<std::byte> assembleDump(const DumpHeader& header, const std::vector<std::vector<std::byte>>& records) {
  const std::string where = fmt::format("dump {} writer {}", header.dumpNumber, header.writerIndex);
  if (header.writerCount == 0 || header.writerIndex >= header.writerCount)
    throw InvalidArgument(fmt::format("{}: writer index {} of {}; expected index < count", where, header.writerIndex,
                                      header.writerCount));
  std::vector<std::byte> out;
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
  for (const std::vector<std::byte>& record : records) {
    const std::string source = where + " record";
    ByteReader r(record.data(), record.size(), 0, source);
    const auto type = r.get<std::uint32_t>("record type");
    r.get<std::uint32_t>("reserved");
    const auto payload = r.get<std::uint64_t>("payload length");
    if (payload + kRecordHeaderBytes + kRecordHashBytes != record.size())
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
  });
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
  return assembleDump(contents.header, records);
}

// ---- DumpReader -------------------------------------------------------------

DumpReader::DumpReader(const std::filesystem::path& path) : source_(path.string()) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) failIo(path, "cannot open dump", errno);
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    failIo(path, "cannot stat dump", err);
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
  const std::byte* ix = bytes_.data() + indexOffset;
  ByteReader ir(ix, indexLength, indexOffset, src);
  if (ir.get<std::uint32_t>("index record type") != static_cast<std::uint32_t>(RecordType::Index))
    ir.fail("the trailer does not point at an index record");
  ir.get<std::uint32_t>("reserved");
  const auto payload = ir.get<std::uint64_t>("index payload length");
  if (payload + kRecordHeaderBytes + kRecordHashBytes != indexLength)
    ir.fail(fmt::format("index payload of {} bytes does not fill the {}-byte index record", payload, indexLength));
  std::uint64_t storedHash;
  std::memcpy(&storedHash, ix + indexLength - kRecordHashBytes, 8);
  if (storedHash != hashOf(ix, indexLength - kRecordHashBytes))
    throw FormatError(fmt::format("{}: offset {}: index checksum mismatch (corrupted)", src, indexOffset));
  const auto count = ir.get<std::uint32_t>("index entry count");
  ir.get<std::uint32_t>("reserved");
  if (count != records || static_cast<std::uint64_t>(count) * kIndexEntryBytes + 8 != payload)
    ir.fail(fmt::format("index holds {} entries in {} bytes; the trailer says {} records", count, payload, records));
  std::uint64_t expectedOffset = kFileHeaderBytes;
  index_.reserve(count);
  for (std::uint32_t i = 0; i < count; ++i) {
    IndexEntry e;
    const auto type = ir.get<std::uint32_t>("index entry type");
    if (type != 1 && type != 2) ir.fail(fmt::format("index entry {} has record type {}; expected 1 or 2", i, type));
    e.type = static_cast<RecordType>(type);
    e.viewId = ir.get<std::uint32_t>("index view id");
    e.brickId = ir.get<std::uint32_t>("index brick id");
    e.layer = ir.get<std::uint32_t>("index layer");
    e.offset = ir.get<std::uint64_t>("index offset");
    e.length = ir.get<std::uint64_t>("index length");
    if (e.offset != expectedOffset || e.length < kRecordHeaderBytes + kRecordHashBytes || e.length > indexOffset - e.offset)
      ir.fail(fmt::format("index entry {} puts a record at {} (+{}); expected one at {} inside the records", i,
                          e.offset, e.length, expectedOffset));
    expectedOffset = e.offset + e.length;
    index_.push_back(e);
  }
  if (expectedOffset != indexOffset)
    ir.fail(fmt::format("records end at {} but the index starts at {}", expectedOffset, indexOffset));

  // View records are small: decode them all now.
  for (const IndexEntry& e : index_) {
    if (e.type != RecordType::View) continue;
    ByteReader body = [&] {
      const std::byte* rec = bytes_.data() + e.offset;
      std::uint64_t h2;
      std::memcpy(&h2, rec + e.length - kRecordHashBytes, 8);
      if (h2 != hashOf(rec, e.length - kRecordHashBytes))
        throw FormatError(fmt::format("{}: offset {}: record (view {}) checksum mismatch (corrupted)", src, e.offset,
                                      e.viewId));
      return ByteReader(rec + kRecordHeaderBytes, e.length - kRecordHeaderBytes - kRecordHashBytes,
                        e.offset + kRecordHeaderBytes, src);
    }();
    View v = decodeView(body);
    if (v.id != e.viewId) body.fail(fmt::format("view record has id {}; the index says {}", v.id, e.viewId));
    if (body.remaining() != 0) body.fail(fmt::format("view record has {} unread bytes", body.remaining()));
    for (const View& seen : views_)
      if (seen.id == v.id) body.fail(fmt::format("view {} appears twice", v.id));
    try {
      validate(v);
    } catch (const InvalidArgument& ex) {
      body.fail(ex.what());
    }
    views_.push_back(std::move(v));
  }
}

PartialPlane DumpReader::readPartial(const IndexEntry& e) const {
  const std::string& src = source_;
  if (e.type != RecordType::Partial)
    throw FormatError(fmt::format("{}: offset {}: index entry is not a partial", src, e.offset));
  const std::byte* rec = bytes_.data() + e.offset;
  ByteReader head(rec, e.length, e.offset, src);
  const auto type = head.get<std::uint32_t>("record type");
  head.get<std::uint32_t>("reserved");
  const auto payload = head.get<std::uint64_t>("payload length");
  if (type != static_cast<std::uint32_t>(RecordType::Partial) ||
      payload + kRecordHeaderBytes + kRecordHashBytes != e.length)
    head.fail(fmt::format("record is a {} of {} payload bytes; the index says a partial of {} bytes", recordName(type),
                          payload, e.length));
  std::uint64_t storedHash;
  std::memcpy(&storedHash, rec + e.length - kRecordHashBytes, 8);
  const std::uint64_t actual = hashOf(rec, e.length - kRecordHashBytes);
  if (storedHash != actual)
    throw FormatError(fmt::format("{}: offset {}: record (partial of brick {}, view {}) checksum mismatch: stored "
                                  "{:016x}, computed {:016x} (corrupted)",
                                  src, e.offset, e.brickId, e.viewId, storedHash, actual));

  ByteReader r(rec + kRecordHeaderBytes, payload, e.offset + kRecordHeaderBytes, src);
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
  if (pre.precision != view->precision)
    r.fail(fmt::format("partial stored as {}; view {} says {}", toString(pre.precision), view->id,
                       toString(view->precision)));
  const auto mask = r.getSpan(pre.maskBytes, "tile mask");
  const auto data = r.getSpan(pre.dataBytes, "pixel data");
  if (r.remaining() != 0) r.fail(fmt::format("partial record has {} unread bytes", r.remaining()));

  PartialPlane p;
  p.viewId = pre.viewId;
  p.brickId = pre.brickId;
  p.layer = pre.layer;
  p.brickBox = pre.brickBox;
  p.rect = pre.rect;
  const std::string problem = detail::decodePixels(
      p, pre.precision, pre.tileSize, {reinterpret_cast<const std::uint8_t*>(mask.data()), mask.size()},
      pre.tilesStored, pre.rawBytes, pre.compressed, data);
  if (!problem.empty())
    throw FormatError(fmt::format("{}: offset {}: partial of brick {}, view {}: {}", src, e.offset, p.brickId, p.viewId,
                                  problem));
  return p;
}

PartialStorage DumpReader::storageOf(const IndexEntry& e) const {
  ByteReader r(bytes_.data() + e.offset + kRecordHeaderBytes, e.length - kRecordHeaderBytes - kRecordHashBytes,
               e.offset + kRecordHeaderBytes, source_);
  const PartialPrefix pre = decodePartialPrefix(r);
  return {pre.precision, detail::tileCount(pre.rect, pre.tileSize), pre.tilesStored, pre.compressed, pre.dataBytes};
}

PartialFootprint DumpReader::footprintOf(const IndexEntry& e) const {
  if (e.type != RecordType::Partial)
    throw FormatError(fmt::format("{}: offset {}: index entry is not a partial", source_, e.offset));
  ByteReader r(bytes_.data() + e.offset + kRecordHeaderBytes, e.length - kRecordHeaderBytes - kRecordHashBytes,
               e.offset + kRecordHeaderBytes, source_);
  const PartialPrefix pre = decodePartialPrefix(r);
  return {pre.brickBox, pre.rect};
}

void DumpReader::releasePages(const IndexEntry& e) const {
  if (!mapping_) return;  // the caller's buffer: not ours to drop
  const auto page = static_cast<std::uintptr_t>(::sysconf(_SC_PAGESIZE));
  const auto begin = reinterpret_cast<std::uintptr_t>(bytes_.data() + e.offset);
  const auto end = begin + e.length;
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
  for (const IndexEntry& e : index_)
    if (e.type == RecordType::Partial) c.partials.push_back(readPartial(e));
  return c;
}

DumpContents decodeDump(std::span<const std::byte> bytes, const std::string& source) {
  return DumpReader(bytes, source).readAll();
}

// ---- files ------------------------------------------------------------------

void writeFileAtomically(const std::filesystem::path& path, std::span<const std::byte> bytes) {
  std::error_code ec;
  if (path.has_parent_path()) {
    std::filesystem::create_directories(path.parent_path(), ec);
    if (ec) failIo(path.parent_path(), "cannot create folder", ec.value());
  }
  const std::filesystem::path temporary = path.string() + fmt::format(".tmp{}", ::getpid());
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) failIo(temporary, "cannot open for writing", errno);
  const auto fail = [&](const char* what) {
    const int err = errno;
    ::close(fd);
    ::unlink(temporary.c_str());
    failIo(temporary, what, err);
  };
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("write failed");
    }
    done += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(temporary.c_str());
    failIo(temporary, "close failed", err);
  }
  if (::rename(temporary.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(temporary.c_str());
    failIo(path, "cannot rename the temporary file into place", err);
  }
}

void writeDumpFile(const std::filesystem::path& path, const DumpContents& contents, const EncodeOptions& options) {
  writeFileAtomically(path, encodeDump(contents, options));
}

DumpContents readDumpFile(const std::filesystem::path& path) { return DumpReader(path).readAll(); }

std::filesystem::path dumpStepFolder(const std::filesystem::path& root, std::uint64_t dumpNumber) {
  return root / fmt::format("dump.{:06}", dumpNumber);
}

std::filesystem::path dumpFilePath(const std::filesystem::path& root, std::uint64_t dumpNumber,
                                   std::uint32_t writerIndex) {
  return dumpStepFolder(root, dumpNumber) / fmt::format("rank.{:06}.kiln", writerIndex);
}

std::vector<std::uint64_t> listDumpSteps(const std::filesystem::path& root) {
  std::error_code ec;
  if (!std::filesystem::is_directory(root, ec))
    throw IoError(fmt::format("{}: not a dump folder (expected a folder holding dump.NNNNNN/)", root.string()));
  std::vector<std::uint64_t> steps;
  for (const auto& entry : std::filesystem::directory_iterator(root)) {
    const std::string name = entry.path().filename().string();
    if (!entry.is_directory() || name.rfind("dump.", 0) != 0 || name.size() <= 5 || name.size() > 25) continue;
    const std::string digits = name.substr(5);
    if (!std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) continue;
    steps.push_back(std::stoull(digits));
  }
  std::sort(steps.begin(), steps.end());
  return steps;
}

std::vector<std::filesystem::path> listDumpFiles(const std::filesystem::path& root, std::uint64_t dumpNumber) {
  std::vector<std::filesystem::path> files;
  const std::filesystem::path folder = dumpStepFolder(root, dumpNumber);
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(folder, ec))
    if (entry.is_regular_file() && entry.path().extension() == ".kiln") files.push_back(entry.path());
  if (ec) failIo(folder, "cannot list dump folder", ec.value());
  std::sort(files.begin(), files.end());
  return files;
}

std::filesystem::path endMarkerPath(const std::filesystem::path& root) { return root / "run.end"; }

void writeEndMarker(const std::filesystem::path& root, std::uint64_t lastDump) {
  const std::string text = fmt::format("{}\n", lastDump);
  writeFileAtomically(endMarkerPath(root), std::as_bytes(std::span(text.data(), text.size())));
}

std::optional<std::uint64_t> readEndMarker(const std::filesystem::path& root) {
  std::error_code ec;
  if (!std::filesystem::exists(endMarkerPath(root), ec)) return std::nullopt;
  FILE* f = std::fopen(endMarkerPath(root).c_str(), "r");
  unsigned long long last = 0;
  const bool ok = f && std::fscanf(f, "%llu", &last) == 1;
  if (f) std::fclose(f);
  if (!ok) throw FormatError(fmt::format("{}: expected the last dump number", endMarkerPath(root).string()));
  return last;
}

}  // namespace kiln::formats
