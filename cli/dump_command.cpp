// SPDX-License-Identifier: Apache-2.0
// kiln dump info | verify FILE.kiln|FOLDER...
#include <filesystem>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli_support.h"
#include "kiln/core/error.h"
#include "kiln/formats/dump_folder.h"
#include "kiln/formats/dump_reader.h"

namespace {

using namespace kiln;
namespace fs = std::filesystem;

// The files named, a folder standing for every dump file in it and below;
// a folder without any is reported (false) and left out.
bool expandFolders(const char* command, const std::vector<std::string>& args, std::vector<std::string>& files) {
  bool all = true;
  for (const std::string& arg : args) {
    std::error_code ec;
    if (!fs::is_directory(arg, ec)) {
      files.push_back(arg);
      continue;
    }
    try {
      const std::vector<fs::path> found = formats::dumpFilesUnder(arg);
      if (found.empty()) {
        fmt::print(stderr, "kiln dump {}: {}: no dump files (*.kiln) in this folder or below\n", command, arg);
        all = false;
      }
      for (const fs::path& f : found) files.push_back(f.string());
    } catch (const Error& e) {
      fmt::print(stderr, "kiln dump {}: {}\n", command, e.what());
      all = false;
    }
  }
  return all;
}

int info(const std::vector<std::string>& args) {
  std::vector<std::string> files;
  int status = expandFolders("info", args, files) ? 0 : 1;
  for (const std::string& file : files) {
    try {
      const formats::DumpReader dump(file);
      const auto& h = dump.header();
      std::size_t partials = 0;
      for (const auto& e : dump.index()) partials += e.type == formats::RecordType::Partial;
      fmt::print("{}: kiln dump {}.{}, dump {}, writer {} of {}, {} views, {} partials, {} bytes\n", file,
                 formats::kDumpFormatMajor, dump.formatMinor(), h.dumpNumber, h.writerIndex, h.writerCount,
                 dump.views().size(), partials, dump.fileBytes());
      if (const auto& team = dump.team()) {
        fmt::print("  team of {} members, {} missing\n", team->members, team->missing.size());
        for (const auto& m : team->missing) fmt::print("  missing member {}: {}\n", m.member, m.reason);
      }
      for (const View& v : dump.views()) fmt::print("  {}\n", toString(v));
      std::uint64_t raw8 = 0;
      for (const auto& e : dump.index()) {
        if (e.type != formats::RecordType::Partial) continue;
        const formats::PartialFootprint f = dump.footprintOf(e);
        const formats::PartialStorage s = dump.storageOf(e);
        raw8 += static_cast<std::uint64_t>(f.rect.area()) * 4;
        fmt::print("  partial: view {}, brick {}, layer {}, rect {}, {} of {} tiles stored, {}{}, {} pixel bytes{}\n",
                   e.viewId, e.brickId, e.layer, toString(f.rect), s.tilesStored, s.tilesTotal, toString(s.precision),
                   s.compression == formats::PixelCompression::Zstd ? "+zstd" : s.compression == formats::PixelCompression::Lz4 ? "+lz4" : "", s.storedBytes, f.rect.empty() ? " (empty)" : "");
      }
      if (raw8 > 0)
        fmt::print("  file / raw 8-bit RGBA rectangles ({} bytes): {:.3f}\n", raw8,
                   static_cast<double>(dump.fileBytes()) / static_cast<double>(raw8));
    } catch (const Error& e) {
      fmt::print(stderr, "kiln dump info: {}\n", e.what());
      status = 1;
    }
  }
  return status;
}

int verify(const std::vector<std::string>& args) {
  std::vector<std::string> files;
  const bool found = expandFolders("verify", args, files);
  int bad = 0;
  for (const std::string& file : files) {
    try {
      formats::DumpReader(file).verify();
      fmt::print("ok {}\n", file);
    } catch (const Error& e) {
      fmt::print("BAD {}\n", e.what());
      ++bad;
    }
  }
  fmt::print("{} of {} dump files verified\n", files.size() - static_cast<std::size_t>(bad), files.size());
  return bad == 0 && found ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Inspect dump files", "kiln dump"};
  app.require_subcommand(1);
  std::vector<std::string> files;
  auto* infoCmd = app.add_subcommand("info", "Views, partials, sizes, precision and compression ratio");
  infoCmd->add_option("FILE", files, "Dump files (*.kiln), or folders: every dump file in them")->required();
  auto* verifyCmd = app.add_subcommand("verify", "Check structure and every checksum; exit 1 if any file is bad");
  verifyCmd->add_option("FILE", files, "Dump files (*.kiln), or folders: every dump file in them")->required();
  if (const std::optional<int> status = cli::parseCommandLine(app, argc, argv)) return *status;
  return cli::runCommand("dump", [&] { return infoCmd->parsed() ? info(files) : verify(files); });
}
