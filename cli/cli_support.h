// SPDX-License-Identifier: Apache-2.0
// What every `kiln` sub-command shares: argument parsing helpers (so a flag
// such as --precision is read one way everywhere), progress lines, and the
// mapping of kiln's errors to exit statuses. Each sub-command is one file
// with its own main(); the `kiln` front end runs the right one.
#pragma once

#include <array>
#include <limits>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "kiln/core/view.h"

namespace CLI {
class App;
}

namespace kiln::cli {

// "kiln: LINE" on stderr.
void progressLine(const std::string& line);

// Comma-separated items, empties dropped.
std::vector<std::string> splitList(const std::string& text, char separator = ',');
// Comma-separated integers, each at least 1; `flag` names the option in errors.
std::vector<int> parsePositiveList(const std::string& text, const char* flag);
// "WxH" with both at least `least`; `flag` names the option in errors.
std::pair<int, int> parseSize(const std::string& text, const char* flag, int least = 1);
// "LOW:HIGH", finite numbers.
std::pair<double, double> parsePair(const std::string& text, const char* flag);
// "I:J" integers.
std::pair<int, int> parseIntPair(const std::string& text, const char* flag);
// "A,B,C", three finite numbers in [low, high] (low itself excluded when
// `aboveLow`); `shape` names them in errors, e.g. "DX,DY,DZ".
std::array<double, 3> parseTriple(const std::string& text, const char* flag, const char* shape, double low, double high,
                                  bool aboveLow = false);
// "A,B,C", three finite numbers > 0.
inline std::array<double, 3> parsePositiveTriple(const std::string& text, const char* flag, const char* shape) {
  return parseTriple(text, flag, shape, 0, std::numeric_limits<double>::max(), true);
}
// "u8", "u16", "f16" or "f32".
PixelPrecision parsePrecision(const std::string& text, const char* flag = "--precision");
// "I/N" with 0 <= I < N.
std::pair<unsigned, unsigned> parseShare(const std::string& text, const char* flag = "--share");

// Parses the command line into `app`; a status when the command ends here:
// 0 after --help or --version, 2 after a usage error (CLI11's own codes,
// 104-109, would tell scripts something other than every other refusal of
// the tool). Either way CLI11 has printed what it says.
std::optional<int> parseCommandLine(CLI::App& app, int argc, char** argv);

// Runs a sub-command's body: kiln::Error -> "kiln NAME: message", exit 2;
// any other exception -> "internal error", exit 3.
int runCommand(const char* name, const std::function<int()>& body);

// For the commands that composite: each item allocates and frees images of
// the target's size. glibc hands such blocks back to the kernel on free, so
// the next item pays a page fault per 4 KiB and the kernel's zeroing (a
// sixth of a finish's time, measured); kept in the heap, they are reused.
// Peak memory is unchanged; it is returned when the process ends.
void keepFreedImagesInTheHeap();

}  // namespace kiln::cli
