// SPDX-License-Identifier: Apache-2.0
// Building exploration files from dumps, range composites of shells, and
// exporting sequences as images or movies.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "kiln/explore/range_compositor.h"
#include "kiln/finish/finish_span.h"
#include "kiln/formats/exploration_file.h"

namespace kiln::explore {

struct BuildOptions {
  std::filesystem::path dumpRoot;
  finish::DumpSpan dumps;
  std::string view;      // the shell view's name
  std::string variable;  // default: the view's name
  PixelPrecision precision = PixelPrecision::F16;
  std::filesystem::path output;
  bool append = false;   // add the span's dumps to an existing file
  std::function<void(const std::string&)> log;
};

struct BuildSummary {
  std::size_t dumps = 0;
  std::vector<std::string> failures;  // dumps that could not be finished (skipped)
};

// Finishes every shell of the view for each dump of the span (streaming,
// alpha kept) and writes them into the exploration file.
BuildSummary buildExploration(const BuildOptions& options);

// Shells first..last (0 innermost) as front-to-back layer indices.
std::pair<int, int> frontToBackRange(const formats::ExplorationInfo& info, int firstShell, int lastShell);

// The reader's layers of one dump, front to back, reduced by `factor`, in a table.
RangeCompositor loadCompositor(const formats::ExplorationReader& reader, std::size_t dumpIndex, int factor = 1);

// Shells first..last of one dump composited directly ("over" layer by
// layer, float): the reference the table is tested against.
RgbaImage compositeShellsDirectly(const formats::ExplorationReader& reader, std::size_t dumpIndex, int firstShell,
                                  int lastShell);

struct ExportOptions {
  std::filesystem::path output;           // folder
  std::vector<std::pair<int, int>> ranges;  // shells; empty: every contiguous range
  finish::DumpSpan dumps;
  bool images = true;                     // VARIABLE.sII-JJ.DDDDDD.png
  std::string movieExtension;             // e.g. "mp4": one movie per range over the dumps (FFmpeg builds)
  std::function<void(std::size_t done, std::size_t total)> progress;
};

struct ExportSummary {
  std::size_t images = 0, movies = 0, ranges = 0;
};

ExportSummary exportSequences(const formats::ExplorationReader& reader, const ExportOptions& options);

// Every contiguous range of n shells: n (n + 1) / 2 of them (136 for 16, 528 for 32).
std::vector<std::pair<int, int>> allRanges(int shells);

}  // namespace kiln::explore
