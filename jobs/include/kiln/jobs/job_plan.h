// SPDX-License-Identifier: Apache-2.0
// `kiln jobs plan`: from a run's shape (ranks, teams, views, image sizes,
// shells, precision) and per-core rates measured on this machine, predict
// dump bytes and files per step, finish memory, and finish time per dump.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "kiln/core/view.h"

namespace kiln::jobs {

struct PlannedView {
  int width = 1024, height = 512;
  int layers = 1;        // shells
  double depth = 0;      // bricks a ray crosses per layer; 0: cbrt(ranks) for one layer, 1.5 per shell
  int count = 1;         // identical views
};

struct RunShape {
  long long ranks = 64;
  long long teams = 8;   // dump files per step (one per team writer)
  std::vector<PlannedView> views;
  PixelPrecision precision = PixelPrecision::F16;
  std::vector<int> finishRanks{1, 8, 64};
};

// Per-core rates, measured by measureRates() in well under a second.
struct MeasuredRates {
  double encodeBytesPerSecond = 0;     // raw partial pixel bytes (stored precision) encoded per second
  double decodeBytesPerSecond = 0;     // same bytes decoded whole (LZ4, unshuffle, convert to float)
  double compositeBytesPerSecond = 0;  // float partial bytes composited ("over") per second
  // Same raw bytes decoded a tile at a time and composited into a target,
  // in one pass, as a finish does each partial: what the plan charges.
  double decodeCompositeBytesPerSecond = 0;
  double pngPixelsPerSecond = 0;       // finished pixels written as PNG per second, beyond the cost per file
  double pngSecondsPerImage = 0;       // each PNG file's own cost (create, fsync, rename, headers)
  double storedOverRaw = 0;            // dump bytes / raw pixel bytes for a typical partial
};

MeasuredRates measureRates(PixelPrecision precision);

// The rates of this machine and build, measured once and kept in
// CACHE/rates-PRECISION.toml (CACHE: $KILN_CACHE_DIR, else
// $XDG_CACHE_HOME/kiln, else ~/.cache/kiln), so a plan starts in
// milliseconds. The file is keyed by the CPU model and the program's size
// and modification time: a new build or machine measures again, as does
// `remeasure`. A cache that cannot be read or written only costs the
// measurement. `note` (optional) says which happened.
MeasuredRates cachedRates(PixelPrecision precision, bool remeasure, std::string* note = nullptr);
std::filesystem::path ratesCacheFolder();

struct PlanResult {
  double partialPixels = 0;    // per dump, all views and layers
  double dumpBytes = 0;        // per dump
  long long filesPerDump = 0;
  long long images = 0;        // per dump (one per view layer)
  double finishMemoryBytes = 0;      // kiln: one target + one partial + indexes
  double srendBufferBytes = 0;       // the paper's finisher: one buffer per team
  double srendTargetBytes = 0;       // the paper's finisher: every shell's target at once
  double cpuSecondsPerDump = 0;      // decode + composite + write, one core
  std::vector<std::pair<int, double>> secondsPerDump;  // (finish ranks, seconds)
};

// Throws InvalidArgument (naming kiln jobs plan's flags) for a shape no run
// has: fewer than one rank, teams outside 1..ranks, a finish rank count
// under 1. planRun checks it too; call it first to refuse before measuring.
void checkRunShape(const RunShape& shape);
PlanResult planRun(const RunShape& shape, const MeasuredRates& rates);

// The paper's 110,592-rank, 216-team PPMstar configuration (section 7).
RunShape srendPaperShape();

std::string formatPlan(const RunShape& shape, const MeasuredRates& rates, const PlanResult& plan);

}  // namespace kiln::jobs
