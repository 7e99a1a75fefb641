// SPDX-License-Identifier: Apache-2.0
// A dump opened for reading: memory-mapped (or over a caller's buffer). The
// constructor checks the header, trailer, index, view and team records;
// partials are checked and decoded on demand, so a finish job can seek to
// the partials of one view.
#pragma once

#include <cstddef>
#include <atomic>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "kiln/formats/dump_file.h"
#include "kiln/formats/partial_record.h"

namespace kiln::formats {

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
  // The format minor version the file was written with (1.x).
  std::uint16_t formatMinor() const { return formatMinor_; }
  const std::vector<View>& views() const { return views_; }
  const std::optional<TeamStatus>& team() const { return team_; }
  const std::vector<IndexEntry>& index() const { return index_; }
  const std::string& source() const { return source_; }
  std::uint64_t fileBytes() const { return bytes_.size(); }

  // Checks the record of a partial index entry and decodes its pixels.
  PartialPlane readPartial(const IndexEntry& entry) const;
  // The same into `out`, reusing its pixel storage (no allocation per
  // partial when a finish streams thousands of them).
  void readPartialInto(const IndexEntry& entry, PartialPlane& out) const;
  // The same checks and decode, a stored tile at a time into a buffer that
  // stays in cache, each handed to `visit` (a finish composites it straight
  // into its target): no partial-sized buffer is written and read back, and
  // the tiles the writer dropped cost nothing.
  void visitPartialTiles(const IndexEntry& entry, const PartialTileVisitor& visit) const;
  // Checks the record (checksum included) and reads its fixed start: the
  // brick box and pixel rectangle, so a finish job can plan the visibility
  // order before decoding any pixel. A damaged record fails here, before
  // the plan could drop it for lying outside the target.
  PartialFootprint footprintOf(const IndexEntry& entry) const;
  PartialStorage storageOf(const IndexEntry& entry) const;
  // Drops the mapped pages of a record from this process's memory (they
  // stay in the page cache), so streaming through a large step keeps the
  // resident set near one record per file: records are dropped in batches
  // of about 1 MiB of file (one system call each), together with any
  // unread record between them (read again, it is mapped again).
  void releasePages(const IndexEntry& entry) const;
  // Every partial of one view, in file order.
  std::vector<PartialPlane> readPartials(std::uint32_t viewId) const;
  // Walks every record, checking framing, checksums and pixels. Throws
  // FormatError at the first problem.
  void verify() const;
  // Everything, verified.
  DumpContents readAll() const;

 private:
  void open();
  // readPartialInto and visitPartialTiles: into p's pixels, or to `visit` (then p gets the header only).
  void decodePartial(const IndexEntry& entry, PartialPlane& p, const PartialTileVisitor* visit) const;
  std::span<const std::byte> recordBytes(const IndexEntry& entry) const;
  // Checks a record's framing and checksum once; later calls for the same
  // record (the plan, then the decode) skip the hash.
  void checkRecord(const IndexEntry& entry, std::string_view what) const;

  std::string source_;
  std::span<const std::byte> bytes_;
  void* mapping_ = nullptr;
  std::size_t mappingLength_ = 0;
  // Records released but not yet dropped: dropped together once they span
  // kReleaseBatch bytes (one madvise and TLB flush per batch, not per record).
  static constexpr std::size_t kReleaseBatch = std::size_t{1} << 20;
  mutable std::mutex releaseMutex_;
  mutable std::uint64_t releaseFrom_ = 0, releaseTo_ = 0;
  DumpHeader header_;
  std::uint16_t formatMinor_ = 0;
  std::vector<View> views_;
  std::optional<TeamStatus> team_;
  std::vector<IndexEntry> index_;
  std::unique_ptr<std::atomic<bool>[]> checked_;  // per index entry: checksum verified
};

}  // namespace kiln::formats
