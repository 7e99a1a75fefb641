// SPDX-License-Identifier: Apache-2.0
// The dump container: the partial planes of one writer (a rank, or a team of
// ranks) for one dump step, with the view records they need. The byte layout
// is specified in formats/dump/DUMP_FORMAT.md; this header is its C++ face.
//
// Solver side: this library links only kiln::core, zlib (CRC32) and fmt.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "kiln/core/partial_plane.h"
#include "kiln/core/view.h"

namespace kiln::formats {

inline constexpr std::uint16_t kDumpFormatMajor = 0;
inline constexpr std::uint16_t kDumpFormatMinor = 1;

struct DumpHeader {
  std::uint64_t dumpNumber = 0;
  std::uint32_t writerIndex = 0;  // this file's writer (rank or team), 0-based
  std::uint32_t writerCount = 1;  // how many writers the step has: lets finish spot a missing file
  friend bool operator==(const DumpHeader&, const DumpHeader&) = default;
};

// Everything one dump file holds, in file order.
struct DumpContents {
  DumpHeader header;
  std::vector<View> views;
  std::vector<PartialPlane> partials;
};

// Serializes the contents to the v0 byte layout (validates every view and
// partial first; throws InvalidArgument naming the bad one).
std::vector<std::byte> encodeDump(const DumpContents& contents);

// Parses and verifies a dump (magic, version, lengths, checksums, references).
// `source` names the bytes in error messages (usually the file path).
DumpContents decodeDump(const std::vector<std::byte>& bytes, const std::string& source);

// Writes the dump atomically: a temporary file in the same folder, then a
// rename, so a reader never sees a half-written dump under the final name.
// Creates missing parent folders. Throws IoError naming the path.
void writeDumpFile(const std::filesystem::path& path, const DumpContents& contents);

// Reads and verifies one dump file. Throws IoError or FormatError naming it.
DumpContents readDumpFile(const std::filesystem::path& path);

// Folder layout: ROOT/dump.NNNNNN/rank.RRRRRR.kiln
std::filesystem::path dumpStepFolder(const std::filesystem::path& root, std::uint64_t dumpNumber);
std::filesystem::path dumpFilePath(const std::filesystem::path& root, std::uint64_t dumpNumber,
                                   std::uint32_t writerIndex);
// Dump numbers present under ROOT, ascending. Throws IoError if ROOT is not a folder.
std::vector<std::uint64_t> listDumpSteps(const std::filesystem::path& root);
// The *.kiln files of one dump step, sorted by name.
std::vector<std::filesystem::path> listDumpFiles(const std::filesystem::path& root,
                                                 std::uint64_t dumpNumber);

}  // namespace kiln::formats
