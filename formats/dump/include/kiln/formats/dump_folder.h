// SPDX-License-Identifier: Apache-2.0
// Where dumps live: ROOT/dump.NNNNNN/rank.RRRRRR.kiln, one file per writer
// per step, and ROOT/run.end once the run is over.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <vector>

namespace kiln::formats {

std::filesystem::path dumpStepFolder(const std::filesystem::path& root, std::uint64_t dumpNumber);
std::filesystem::path dumpFilePath(const std::filesystem::path& root, std::uint64_t dumpNumber,
                                   std::uint32_t writerIndex);
// Dump numbers present under ROOT, ascending. Throws IoError if ROOT is not a folder.
std::vector<std::uint64_t> listDumpSteps(const std::filesystem::path& root);
// The *.kiln files of one dump step, sorted by name (temporaries excluded).
std::vector<std::filesystem::path> listDumpFiles(const std::filesystem::path& root, std::uint64_t dumpNumber);
// Every *.kiln file in `folder` and below (a dump root, one step's folder,
// anything holding them), sorted by path, temporaries excluded. Throws
// IoError if `folder` cannot be listed.
std::vector<std::filesystem::path> dumpFilesUnder(const std::filesystem::path& folder);

// The end-of-run marker ROOT/run.end: a solver writes it once, after its
// last dump is published, so `kiln finish --follow` knows to stop. It holds
// the last dump number as text.
std::filesystem::path endMarkerPath(const std::filesystem::path& root);
void writeEndMarker(const std::filesystem::path& root, std::uint64_t lastDump);
// The last dump number, or nullopt while the run goes on.
std::optional<std::uint64_t> readEndMarker(const std::filesystem::path& root);

}  // namespace kiln::formats
