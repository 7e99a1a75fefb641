// SPDX-License-Identifier: Apache-2.0
#include "kiln/formats/dump_folder.h"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <span>
#include <string>
#include <string_view>

#include <fmt/format.h>

#include "kiln/core/atomic_file.h"
#include "kiln/core/error.h"

namespace kiln::formats {
namespace fs = std::filesystem;

namespace {

// A published dump file: *.kiln, not a writer's temporary.
bool isDumpFile(const fs::directory_entry& entry) {
  return entry.is_regular_file() && entry.path().extension() == ".kiln" && !isAtomicTemporary(entry.path());
}

}  // namespace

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
  for (const auto& entry : fs::directory_iterator(root, ec)) {
    const std::string name = entry.path().filename().string();
    // dump.NNNNNN: at least six digits, up to the 20 of the largest 64-bit number.
    if (!entry.is_directory() || name.rfind("dump.", 0) != 0 || name.size() <= 5 || name.size() > 25) continue;
    const std::string_view digits = std::string_view(name).substr(5);
    if (!std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) continue;
    std::uint64_t number = 0;
    const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), number);
    if (error != std::errc() || end != digits.data() + digits.size()) continue;  // past 2^64 - 1: not a step of ours
    steps.push_back(number);
  }
  if (ec) throw IoError(fmt::format("{}: cannot list dump folder: {}", root.string(), ec.message()));
  std::sort(steps.begin(), steps.end());
  return steps;
}

std::vector<fs::path> listDumpFiles(const fs::path& root, std::uint64_t dumpNumber) {
  std::vector<fs::path> files;
  const fs::path folder = dumpStepFolder(root, dumpNumber);
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(folder, ec))
    if (isDumpFile(entry)) files.push_back(entry.path());
  if (ec) throw IoError(fmt::format("{}: cannot list dump folder: {}", folder.string(), ec.message()));
  std::sort(files.begin(), files.end());
  return files;
}

std::vector<fs::path> dumpFilesUnder(const fs::path& folder) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(folder, ec); !ec && it != fs::recursive_directory_iterator(); it.increment(ec))
    if (isDumpFile(*it)) files.push_back(it->path());
  if (ec) throw IoError(fmt::format("{}: cannot list folder: {}", folder.string(), ec.message()));
  std::sort(files.begin(), files.end());
  return files;
}

fs::path endMarkerPath(const fs::path& root) { return root / "run.end"; }

void writeEndMarker(const fs::path& root, std::uint64_t lastDump) {
  const std::string text = fmt::format("{}\n", lastDump);
  writeFileAtomically(endMarkerPath(root), std::as_bytes(std::span(text.data(), text.size())));
}

std::optional<std::uint64_t> readEndMarker(const fs::path& root) {
  std::error_code ec;
  if (!fs::exists(endMarkerPath(root), ec)) return std::nullopt;
  FILE* f = std::fopen(endMarkerPath(root).c_str(), "r");
  unsigned long long last = 0;
  const bool ok = f && std::fscanf(f, "%llu", &last) == 1;
  if (f) std::fclose(f);
  if (!ok) throw FormatError(fmt::format("{}: expected the last dump number", endMarkerPath(root).string()));
  return last;
}

}  // namespace kiln::formats
