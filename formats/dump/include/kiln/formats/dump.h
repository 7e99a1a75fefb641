// SPDX-License-Identifier: Apache-2.0
// The dump container: the partial planes of one writer (a rank, or a team of
// ranks) for one dump step, with the view records they need. The byte layout
// is specified in formats/dump/DUMP_FORMAT.md; this header is its C++ face.
//
// Solver side: this library links only kiln::core, zstd, xxHash and fmt.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "kiln/core/partial_plane.h"
#include "kiln/core/view.h"

namespace kiln::formats {

inline constexpr std::uint16_t kDumpFormatMajor = 1;
inline constexpr std::uint16_t kDumpFormatMinor = 2;

struct DumpHeader {
  std::uint64_t dumpNumber = 0;
  std::uint32_t writerIndex = 0;  // this file's writer (rank or team), 0-based
  std::uint32_t writerCount = 1;  // how many writers the step has: lets finish spot a missing file
  friend bool operator==(const DumpHeader&, const DumpHeader&) = default;
};

// Everything one dump file holds, decoded, in file order.
struct DumpContents {
  DumpHeader header;
  std::vector<View> views;
  std::vector<PartialPlane> partials;
};

struct EncodeOptions {
  int zstdLevel = 1;   // 0: uncompressed; negative: zstd fast modes; 1 compresses as well as 3 here, faster
  int tileSize = 16;   // fully transparent tiles of tileSize^2 pixels are not stored
};

enum class RecordType : std::uint32_t { View = 1, Partial = 2, Index = 3 };

// One entry of the footer index: where a record sits, and what it is.
struct IndexEntry {
  RecordType type = RecordType::View;
  std::uint32_t viewId = 0;
  std::uint32_t brickId = 0;  // partials only
  std::uint32_t layer = 0;    // partials only
  std::uint64_t offset = 0;   // of the record header, from the file start
  std::uint64_t length = 0;   // whole record: header, payload and checksum
};

// What a partial record costs on disk, for `kiln dump info`.
struct PartialStorage {
  PixelPrecision precision = PixelPrecision::F16;
  std::uint32_t tilesTotal = 0;
  std::uint32_t tilesStored = 0;  // the others are fully transparent
  bool compressed = false;
  std::uint64_t storedBytes = 0;  // pixel bytes in the file
};

struct PartialFootprint {
  Box3 brickBox;
  PixelRect rect;
};

// ---- Encoding: one self-contained record at a time, so MPI team members can
// encode their own records and a team writer can assemble them. -------------

std::vector<std::byte> encodeViewRecord(const View& view);
// The partial's pixels are stored in `view.precision`. Validates the partial
// against the view (rect inside the image, pixel count); throws InvalidArgument.
std::vector<std::byte> encodePartialRecord(const PartialPlane& partial, const View& view, const EncodeOptions& options);
// A whole file from encoded records (views before the partials that use
// them), with the footer index and trailer. Checks the records' framing.
std::vector<std::byte> assembleDump(const DumpHeader& header, const std::vector<std::vector<std::byte>>& records);
// encodeViewRecord + encodePartialRecord + assembleDump, with validation.
std::vector<std::byte> encodeDump(const DumpContents& contents, const EncodeOptions& options = {});

// ---- Decoding --------------------------------------------------------------

// A dump opened for reading: memory-mapped (or over a caller's buffer). The
// constructor checks the header, trailer and index; partials are decoded and
// checksummed on demand, so a finish job can seek to one view.
class DumpReader {
 public:
  // Maps the file. Throws IoError or FormatError naming it.
  explicit DumpReader(const std::filesystem::path& path);
  // Reads from bytes the caller keeps alive; `source` names them in errors.
  DumpReader(std::span<const std::byte> bytes, std::string source);
  ~DumpReader();
  DumpReader(const DumpReader&) = delete;
  DumpReader& operator=(const DumpReader&) = delete;

  const DumpHeader& header() const { return header_; }
  const std::vector<View>& views() const { return views_; }
  const std::vector<IndexEntry>& index() const { return index_; }
  const std::string& source() const { return source_; }
  std::uint64_t fileBytes() const { return bytes_.size(); }

  // Decodes (and checksums) the partial of index entry `entry`.
  PartialPlane readPartial(const IndexEntry& entry) const;
  PartialStorage storageOf(const IndexEntry& entry) const;
  // The brick box and pixel rectangle of a partial, from its record's fixed
  // start, without decoding or checksumming its pixels: enough to plan the
  // visibility order before any pixel is read. readPartial still checks all.
  PartialFootprint footprintOf(const IndexEntry& entry) const;
  // Drops the mapped pages of a record from this process's memory (they
  // stay in the page cache), so streaming through a large step keeps the
  // resident set near one record.
  void releasePages(const IndexEntry& entry) const;
  // Every partial of one view, in file order.
  std::vector<PartialPlane> readPartials(std::uint32_t viewId) const;
  // Walks every record in file order, checking framing, checksums and that
  // the index describes exactly them. Throws FormatError at the first problem.
  void verify() const;
  // Everything, verified.
  DumpContents readAll() const;

 private:
  void open();

  std::string source_;
  std::span<const std::byte> bytes_;
  void* mapping_ = nullptr;
  std::size_t mappingLength_ = 0;
  DumpHeader header_;
  std::vector<View> views_;
  std::vector<IndexEntry> index_;
};

DumpContents decodeDump(std::span<const std::byte> bytes, const std::string& source);

// ---- Files -----------------------------------------------------------------

// Writes bytes to a temporary file in the same folder, then renames it into
// place, so a reader never sees a half-written file under the final name.
// Creates missing parent folders. On failure removes the temporary file and
// throws IoError naming the path; an existing file of that name is untouched.
void writeFileAtomically(const std::filesystem::path& path, std::span<const std::byte> bytes);

void writeDumpFile(const std::filesystem::path& path, const DumpContents& contents, const EncodeOptions& options = {});
// Reads and verifies one dump file. Throws IoError or FormatError naming it.
DumpContents readDumpFile(const std::filesystem::path& path);

// Folder layout: ROOT/dump.NNNNNN/rank.RRRRRR.kiln
std::filesystem::path dumpStepFolder(const std::filesystem::path& root, std::uint64_t dumpNumber);
std::filesystem::path dumpFilePath(const std::filesystem::path& root, std::uint64_t dumpNumber,
                                   std::uint32_t writerIndex);
// Dump numbers present under ROOT, ascending. Throws IoError if ROOT is not a folder.
std::vector<std::uint64_t> listDumpSteps(const std::filesystem::path& root);
// The end-of-run marker ROOT/run.end: a solver writes it once, after its
// last dump is published, so `kiln finish --follow` knows to stop. It holds
// the last dump number as text.
std::filesystem::path endMarkerPath(const std::filesystem::path& root);
void writeEndMarker(const std::filesystem::path& root, std::uint64_t lastDump);
// The last dump number, or nullopt while the run goes on.
std::optional<std::uint64_t> readEndMarker(const std::filesystem::path& root);

// The *.kiln files of one dump step, sorted by name.
std::vector<std::filesystem::path> listDumpFiles(const std::filesystem::path& root,
                                                 std::uint64_t dumpNumber);

}  // namespace kiln::formats
