// SPDX-License-Identifier: Apache-2.0
// One dump file: the partial planes of one writer (a rank, or a team of
// ranks) for one dump step, with the view records they need, a footer index
// and a trailer. The byte layout is formats/dump/DUMP_FORMAT.md.
//
// Solver side: kiln::dump links only kiln::core, LZ4, zstd, xxHash and fmt.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "kiln/core/partial_plane.h"
#include "kiln/core/view.h"

namespace kiln::formats {

inline constexpr std::uint16_t kDumpFormatMajor = 1;
inline constexpr std::uint16_t kDumpFormatMinor = 5;

struct DumpHeader {
  std::uint64_t dumpNumber = 0;
  std::uint32_t writerIndex = 0;  // this file's writer (rank or team), 0-based
  std::uint32_t writerCount = 1;  // how many writers the step has: lets finish spot a missing file
  friend bool operator==(const DumpHeader&, const DumpHeader&) = default;
};

enum class RecordType : std::uint32_t { View = 1, Partial = 2, Index = 3, Team = 4 };

// A file's account of its writers' losses (format 1.3): how many ranks the
// file's team has, and which member's partials are missing, for one view or
// for all of them, and why (a failed render call, a failed encode, a view
// that disagrees with the team's). A finish job fails the items those views
// make and names the member, rather than finishing images with bricks
// silently missing. Files of one rank carry one only when something is missing.
struct TeamStatus {
  struct Missing {
    std::uint32_t member = 0;
    std::optional<std::uint32_t> view;  // unset: every view of the step
    std::string reason;
    friend bool operator==(const Missing&, const Missing&) = default;
  };
  std::uint32_t members = 1;
  std::vector<Missing> missing;
  bool complete() const { return missing.empty(); }
  // Whether view `viewId` misses a member's partials.
  bool lacks(std::uint32_t viewId) const;
  friend bool operator==(const TeamStatus&, const TeamStatus&) = default;
};

// Everything one dump file holds, decoded.
struct DumpContents {
  DumpHeader header;
  std::vector<View> views;
  std::vector<PartialPlane> partials;
  std::optional<TeamStatus> team;  // team files only
};

// One entry of the footer index: where a record sits, and what it is.
struct IndexEntry {
  RecordType type = RecordType::View;
  std::uint32_t viewId = 0;
  std::uint32_t brickId = 0;  // partials only
  std::uint32_t layer = 0;    // partials only
  std::uint64_t offset = 0;   // of the record header, from the file start
  std::uint64_t length = 0;   // whole record: header, payload and checksum
};

// How a partial's pixel planes are stored: the partial record's compression
// byte (DUMP_FORMAT.md). LZ4 is the default because a finish waits on the
// decode and a solver on the encode: whole finishes of the demo run
// 1.09-1.17x faster than with zstd 1 for dumps 9-11 % larger
// (`bench/bench_finish_files.py --codecs`); per partial, encode and decode
// are ~1.35x faster (`bench_dump`'s table).
enum class PixelCompression : std::uint8_t { None = 0, Zstd = 1, Lz4 = 2 };

struct EncodeOptions {
  PixelCompression compression = PixelCompression::Lz4;
  int zstdLevel = 1;   // with Zstd: negative for zstd's fast modes; 1 compresses as well as 3 here, faster
  int tileSize = 16;   // fully transparent tiles of tileSize^2 pixels are not stored
};

// "lz4", "zstd" (level 1), "zstd:LEVEL" (-7..19) or "none", as the
// KILN_DUMP_COMPRESSION variable and the --dump-compression options take it.
// Throws InvalidArgument naming `text` and what is accepted.
EncodeOptions withCompression(EncodeOptions options, std::string_view text);
// The same spelling back ("zstd:3").
std::string compressionName(const EncodeOptions& options);
// The compression a writer uses: `text` where given (a command's
// --dump-compression), else KILN_DUMP_COMPRESSION where set (so a solver
// chooses without a rebuild), else LZ4. Throws InvalidArgument naming the
// variable when it is wrong.
EncodeOptions chooseCompression(std::string_view text = {});

std::vector<std::byte> encodeTeamRecord(const TeamStatus& team);

// A whole file from encoded records (views before the partials that use
// them; at most one team record), with the footer index and trailer. Checks
// the records' framing. Throws InvalidArgument.
std::vector<std::byte> assembleDump(const DumpHeader& header, const std::vector<std::vector<std::byte>>& records);
// Encodes every record of `contents` and assembles them, with validation.
std::vector<std::byte> encodeDump(const DumpContents& contents, const EncodeOptions& options = {});
// Decodes and verifies a whole file held in memory; `source` names it in errors.
DumpContents decodeDump(std::span<const std::byte> bytes, const std::string& source);

// encodeDump, written atomically and durably (kiln/core/atomic_file.h).
void writeDumpFile(const std::filesystem::path& path, const DumpContents& contents, const EncodeOptions& options = {});
// Reads and verifies one dump file. Throws IoError or FormatError naming it.
DumpContents readDumpFile(const std::filesystem::path& path);

}  // namespace kiln::formats
