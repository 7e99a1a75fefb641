// SPDX-License-Identifier: Apache-2.0
// Dump container v0: encoder, verifying decoder and file helpers.
// The layout is specified byte by byte in formats/dump/DUMP_FORMAT.md.
#include "kiln/formats/dump.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <system_error>

#include <fmt/format.h>
#include <unistd.h>
#include <zlib.h>

#include "byte_stream.h"
#include "kiln/core/error.h"

namespace kiln::formats {
namespace {

using detail::ByteReader;
using detail::ByteWriter;
namespace fs = std::filesystem;

constexpr char kMagic[8] = {'K', 'I', 'L', 'N', 'D', 'U', 'M', 'P'};
constexpr std::uint32_t kFileHeaderBytes = 40;
constexpr std::uint32_t kRecordHeaderBytes = 16;

enum RecordType : std::uint32_t { kViewRecord = 1, kPartialRecord = 2, kEndRecord = 0xFFFFFFFFu };
enum PixelEncoding : std::uint8_t { kFloat32Rgba = 0 };
enum Compression : std::uint8_t { kNoCompression = 0 };

std::uint32_t crc32Of(const std::byte* data, std::size_t size) {
  uLong crc = crc32(0L, Z_NULL, 0);
  // zlib takes uInt lengths: feed large buffers in pieces.
  while (size > 0) {
    const auto piece = static_cast<uInt>(std::min<std::size_t>(size, 1u << 30));
    crc = crc32(crc, reinterpret_cast<const Bytef*>(data), piece);
    data += piece;
    size -= piece;
  }
  return static_cast<std::uint32_t>(crc);
}

const char* recordName(std::uint32_t type) {
  switch (type) {
    case kViewRecord: return "view";
    case kPartialRecord: return "partial";
    case kEndRecord: return "end";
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

void encodeView(ByteWriter& w, const View& v) {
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
}

void encodePartial(ByteWriter& w, const PartialPlane& p) {
  w.put(p.viewId);
  w.put(p.brickId);
  putBox(w, p.brickBox);
  w.put(static_cast<std::int32_t>(p.rect.x0));
  w.put(static_cast<std::int32_t>(p.rect.y0));
  w.put(static_cast<std::int32_t>(p.rect.x1));
  w.put(static_cast<std::int32_t>(p.rect.y1));
  w.put(kFloat32Rgba);
  w.put(kNoCompression);
  w.put(std::uint16_t{0});
  const std::uint64_t bytes = p.pixels.size() * sizeof(PremultipliedRgba);
  w.put(bytes);
  w.putBytes(p.pixels.data(), bytes);
}

// Appends one record: header, payload from `body`, CRC32 of header + payload.
template <class Body>
void putRecord(std::vector<std::byte>& out, std::uint32_t type, Body&& body) {
  ByteWriter w(out);
  const std::size_t start = w.size();
  w.put(type);
  w.put(std::uint32_t{0});
  w.put(std::uint64_t{0});  // payload length, patched below
  body(w);
  const std::uint64_t payload = w.size() - start - kRecordHeaderBytes;
  w.patch(start + 8, payload);
  w.put(crc32Of(out.data() + start, out.size() - start));
}

void checkPartialAgainstView(const PartialPlane& p, const View& v, const std::string& where) {
  const PixelRect& r = p.rect;
  if (!r.empty() && (r.x0 < 0 || r.y0 < 0 || r.x1 > v.width || r.y1 > v.height))
    throw FormatError(fmt::format("{}: partial of brick {} for view {}: rect {} lies outside the {}x{} image",
                                  where, p.brickId, p.viewId, toString(r), v.width, v.height));
  if (p.pixels.size() != static_cast<std::size_t>(r.area()))
    throw FormatError(fmt::format("{}: partial of brick {} for view {}: {} pixels for rect {}; expected {}",
                                  where, p.brickId, p.viewId, p.pixels.size(), toString(r), r.area()));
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
  if (projection > 1) r.fail(fmt::format("camera projection {}; expected 0 or 1", projection));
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
  return v;
}

PartialPlane decodePartial(ByteReader& r) {
  PartialPlane p;
  p.viewId = r.get<std::uint32_t>("partial view id");
  p.brickId = r.get<std::uint32_t>("partial brick id");
  p.brickBox = getBox(r, "partial brick box");
  p.rect.x0 = r.get<std::int32_t>("partial rect");
  p.rect.y0 = r.get<std::int32_t>("partial rect");
  p.rect.x1 = r.get<std::int32_t>("partial rect");
  p.rect.y1 = r.get<std::int32_t>("partial rect");
  const auto encoding = r.get<std::uint8_t>("pixel encoding");
  const auto compression = r.get<std::uint8_t>("compression");
  r.get<std::uint16_t>("reserved");
  if (encoding != kFloat32Rgba)
    r.fail(fmt::format("pixel encoding {}; this build reads 0 (float32 RGBA)", encoding));
  if (compression != kNoCompression)
    r.fail(fmt::format("compression {}; this build reads 0 (none)", compression));
  const auto bytes = r.get<std::uint64_t>("pixel byte count");
  const std::uint64_t expected = static_cast<std::uint64_t>(p.rect.area()) * sizeof(PremultipliedRgba);
  if (bytes != expected)
    r.fail(fmt::format("pixel byte count {} for rect {}; expected {}", bytes, toString(p.rect), expected));
  const std::byte* src = r.getBytes(bytes, "pixels");
  p.pixels.resize(static_cast<std::size_t>(p.rect.area()));
  std::memcpy(p.pixels.data(), src, bytes);
  return p;
}

[[noreturn]] void failIo(const fs::path& path, const std::string& what, int err) {
  throw IoError(fmt::format("{}: {}: {}", path.string(), what, std::strerror(err)));
}

}  // namespace

std::vector<std::byte> encodeDump(const DumpContents& contents) {
  const std::string where = fmt::format("dump {} writer {}", contents.header.dumpNumber,
                                        contents.header.writerIndex);
  if (contents.header.writerCount == 0 || contents.header.writerIndex >= contents.header.writerCount)
    throw InvalidArgument(fmt::format("{}: writer index {} of {}; expected index < count", where,
                                      contents.header.writerIndex, contents.header.writerCount));
  for (const View& v : contents.views) validate(v);
  for (const PartialPlane& p : contents.partials) {
    auto view = std::find_if(contents.views.begin(), contents.views.end(),
                             [&](const View& v) { return v.id == p.viewId; });
    if (view == contents.views.end())
      throw InvalidArgument(fmt::format("{}: partial of brick {} names view {}, which the dump lacks",
                                        where, p.brickId, p.viewId));
    checkPartialAgainstView(p, *view, where);
  }

  std::vector<std::byte> out;
  ByteWriter w(out);
  w.putBytes(kMagic, sizeof kMagic);
  w.put(kDumpFormatMajor);
  w.put(kDumpFormatMinor);
  w.put(kFileHeaderBytes);
  w.put(contents.header.dumpNumber);
  w.put(contents.header.writerIndex);
  w.put(contents.header.writerCount);
  w.put(std::uint32_t{0});  // flags
  w.put(crc32Of(out.data(), out.size()));

  for (const View& v : contents.views) putRecord(out, kViewRecord, [&](ByteWriter& b) { encodeView(b, v); });
  for (const PartialPlane& p : contents.partials)
    putRecord(out, kPartialRecord, [&](ByteWriter& b) { encodePartial(b, p); });
  const auto records = static_cast<std::uint32_t>(contents.views.size() + contents.partials.size());
  const std::uint64_t bytesBefore = out.size();
  putRecord(out, kEndRecord, [&](ByteWriter& b) {
    b.put(records);
    b.put(bytesBefore);
  });
  return out;
}

DumpContents decodeDump(const std::vector<std::byte>& bytes, const std::string& source) {
  DumpContents contents;
  ByteReader header(bytes.data(), bytes.size(), 0, source);
  const std::byte* magic = header.getBytes(sizeof kMagic, "file header");
  if (std::memcmp(magic, kMagic, sizeof kMagic) != 0)
    throw FormatError(fmt::format("{}: offset 0: not a kiln dump (magic is not 'KILNDUMP')", source));
  const auto major = header.get<std::uint16_t>("format major version");
  const auto minor = header.get<std::uint16_t>("format minor version");
  if (major != kDumpFormatMajor)
    throw FormatError(fmt::format("{}: dump format {}.{}; this build reads {}.x (upgrade kiln to read it)",
                                  source, major, minor, kDumpFormatMajor));
  const auto headerBytes = header.get<std::uint32_t>("header length");
  if (headerBytes != kFileHeaderBytes)
    header.fail(fmt::format("header length {}; expected {}", headerBytes, kFileHeaderBytes));
  contents.header.dumpNumber = header.get<std::uint64_t>("dump number");
  contents.header.writerIndex = header.get<std::uint32_t>("writer index");
  contents.header.writerCount = header.get<std::uint32_t>("writer count");
  header.get<std::uint32_t>("flags");
  const auto storedHeaderCrc = header.get<std::uint32_t>("header checksum");
  if (storedHeaderCrc != crc32Of(bytes.data(), kFileHeaderBytes - 4))
    throw FormatError(fmt::format("{}: offset 0: file header checksum mismatch (corrupted header)", source));
  if (contents.header.writerCount == 0 || contents.header.writerIndex >= contents.header.writerCount)
    throw FormatError(fmt::format("{}: writer index {} of {}; expected index < count", source,
                                  contents.header.writerIndex, contents.header.writerCount));

  std::size_t offset = kFileHeaderBytes;
  std::uint32_t recordIndex = 0;
  bool ended = false;
  while (!ended) {
    if (offset == bytes.size())
      throw FormatError(fmt::format("{}: offset {}: file ends after {} records without an end record (truncated)",
                                    source, offset, recordIndex));
    ByteReader rec(bytes.data() + offset, bytes.size() - offset, offset, source);
    const auto type = rec.get<std::uint32_t>(fmt::format("record {} header", recordIndex));
    rec.get<std::uint32_t>("record reserved");
    const auto payload = rec.get<std::uint64_t>("record payload length");
    if (payload > rec.remaining() || rec.remaining() - payload < 4)
      rec.fail(fmt::format("record {} ({}) claims {} payload bytes but only {} remain (truncated)",
                           recordIndex, recordName(type), payload, rec.remaining()));
    const std::size_t recordBytes = kRecordHeaderBytes + payload;
    std::uint32_t storedCrc;
    std::memcpy(&storedCrc, bytes.data() + offset + recordBytes, 4);
    const std::uint32_t actualCrc = crc32Of(bytes.data() + offset, recordBytes);
    if (storedCrc != actualCrc)
      throw FormatError(fmt::format("{}: offset {}: record {} ({}) checksum mismatch: stored {:08x}, computed {:08x} (corrupted)",
                                    source, offset, recordIndex, recordName(type), storedCrc, actualCrc));

    ByteReader body(bytes.data() + offset + kRecordHeaderBytes, payload, offset + kRecordHeaderBytes, source);
    switch (type) {
      case kViewRecord: {
        View v = decodeView(body);
        for (const View& seen : contents.views)
          if (seen.id == v.id) body.fail(fmt::format("view {} appears twice", v.id));
        try {
          validate(v);
        } catch (const InvalidArgument& e) {
          body.fail(e.what());
        }
        contents.views.push_back(std::move(v));
        break;
      }
      case kPartialRecord: {
        PartialPlane p = decodePartial(body);
        auto view = std::find_if(contents.views.begin(), contents.views.end(),
                                 [&](const View& v) { return v.id == p.viewId; });
        if (view == contents.views.end())
          body.fail(fmt::format("partial of brick {} names view {}, which no earlier record defines",
                                p.brickId, p.viewId));
        checkPartialAgainstView(p, *view, fmt::format("{}: offset {}", source, offset));
        contents.partials.push_back(std::move(p));
        break;
      }
      case kEndRecord: {
        const auto count = body.get<std::uint32_t>("end record count");
        const auto before = body.get<std::uint64_t>("end record offset");
        if (count != recordIndex || before != offset)
          body.fail(fmt::format("end record says {} records before offset {}; found {} before offset {}",
                                count, before, recordIndex, offset));
        ended = true;
        break;
      }
      default:
        rec.fail(fmt::format("record {} has unknown type {}; this build reads format {}.{}", recordIndex,
                             type, kDumpFormatMajor, kDumpFormatMinor));
    }
    if (!ended && body.remaining() != 0)
      body.fail(fmt::format("record {} ({}) has {} unread payload bytes", recordIndex, recordName(type),
                            body.remaining()));
    offset += recordBytes + 4;
    ++recordIndex;
  }
  if (offset != bytes.size())
    throw FormatError(fmt::format("{}: offset {}: {} bytes follow the end record", source, offset,
                                  bytes.size() - offset));
  return contents;
}

void writeDumpFile(const fs::path& path, const DumpContents& contents) {
  const std::vector<std::byte> bytes = encodeDump(contents);
  std::error_code ec;
  if (path.has_parent_path()) {
    fs::create_directories(path.parent_path(), ec);
    if (ec) failIo(path.parent_path(), "cannot create folder", ec.value());
  }
  const fs::path temporary = path.string() + fmt::format(".tmp{}", ::getpid());
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) failIo(temporary, "cannot open for writing", errno);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) {
      const int err = errno;
      fs::remove(temporary, ec);
      failIo(temporary, "write failed", err);
    }
  }
  fs::rename(temporary, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    failIo(path, "cannot rename the temporary file into place", ec.value());
  }
}

DumpContents readDumpFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) failIo(path, "cannot open dump", errno);
  const std::streamsize size = in.tellg();
  std::vector<std::byte> bytes(static_cast<std::size_t>(size));
  in.seekg(0);
  in.read(reinterpret_cast<char*>(bytes.data()), size);
  if (!in) failIo(path, "read failed", errno);
  return decodeDump(bytes, path.string());
}

fs::path dumpStepFolder(const fs::path& root, std::uint64_t dumpNumber) {
  return root / fmt::format("dump.{:06}", dumpNumber);
}

fs::path dumpFilePath(const fs::path& root, std::uint64_t dumpNumber, std::uint32_t writerIndex) {
  return dumpStepFolder(root, dumpNumber) / fmt::format("rank.{:06}.kiln", writerIndex);
}

std::vector<std::uint64_t> listDumpSteps(const fs::path& root) {
  std::error_code ec;
  if (!fs::is_directory(root, ec))
    throw IoError(fmt::format("{}: not a dump folder (expected a folder holding dump.NNNNNN/)", root.string()));
  std::vector<std::uint64_t> steps;
  for (const auto& entry : fs::directory_iterator(root)) {
    const std::string name = entry.path().filename().string();
    if (!entry.is_directory() || name.rfind("dump.", 0) != 0 || name.size() <= 5) continue;
    const std::string digits = name.substr(5);
    if (!std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) continue;
    steps.push_back(std::stoull(digits));
  }
  std::sort(steps.begin(), steps.end());
  return steps;
}

std::vector<fs::path> listDumpFiles(const fs::path& root, std::uint64_t dumpNumber) {
  std::vector<fs::path> files;
  const fs::path folder = dumpStepFolder(root, dumpNumber);
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(folder, ec))
    if (entry.is_regular_file() && entry.path().extension() == ".kiln") files.push_back(entry.path());
  if (ec) failIo(folder, "cannot list dump folder", ec.value());
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace kiln::formats
