// SPDX-License-Identifier: Apache-2.0
// `kiln render INPUT --var NAME`: solver output (netCDF WRF/CM1, HDF5) split
// into bricks as solver ranks would own them, rendered a brick at a time
// (bounded memory), written as dumps that `kiln finish` turns into images,
// or finished straight into one image for a first look.
#pragma once

#include <array>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "kiln/core/view.h"
#include "kiln/formats/dump_file.h"
#include "kiln/formats/solver_file.h"
#include "kiln/render/transfer_function.h"

namespace kiln::jobs {
class MpiSession;
}

namespace kiln::pipelines {

// How values become the transfer function's f in [0, 1].
struct Scaling {
  enum class Mode { Auto, Range, Log, Symmetric } mode = Mode::Auto;
  std::optional<double> low, high;  // Range / Log: the range in data units; Symmetric: high = max |v|
  double lowPercentile = 1, highPercentile = 99;  // Auto (and Log / Symmetric without a range)
};

struct SolverRenderOptions {
  std::string input;     // FILE.nc or FILE.h5:/dataset
  std::string variable;  // NAME, A+B+C or speed(U,V[,W])
  formats::ArrayOrder order = formats::ArrayOrder::C;
  std::string times = "0";  // "all", "T" or "A:B"
  std::filesystem::path viewsFile;  // TOML; empty: one oblique view of the whole domain
  std::filesystem::path dumpRoot;   // write dumps here (dump number = time index)
  std::filesystem::path image;      // and/or finish the first view into this image
  std::array<int, 3> bricks{0, 0, 0};  // 0: automatic (bricks of at most ~96 cells a side)
  Scaling scaling;
  std::string colormap = "viridis";
  std::filesystem::path colormapFile;  // lines "f r g b [a]", or 256 lines "r g b [a]"
  double opacity = 0.35;               // per cell at the top of the range
  std::optional<std::array<double, 3>> spacing;  // overrides the file's cell sizes
  double verticalScale = 1;
  int width = 800, height = 600;
  int threads = 0;
  formats::EncodeOptions encode;  // the dumps' compression
  std::function<void(const std::string&)> progress;
  // Under mpirun: the job's ranks; each renders its own brick. Null: one process.
  const jobs::MpiSession* mpi = nullptr;
};

struct SolverRenderSummary {
  formats::GridDescription grid;
  std::array<int, 3> bricks{};
  double valueLow = 0, valueHigh = 1;  // the range used (log10 for Log)
  std::vector<int> times;
  std::vector<View> views;
  std::vector<std::filesystem::path> images;
  double seconds = 0;
};

SolverRenderSummary renderSolverOutput(const SolverRenderOptions& options);

// Bricks per axis for one process: `given` where above 0, else bricks of
// about 96 cells, doubled in side until the split makes at most `most`
// bricks (or one brick along every such axis).
std::array<int, 3> bricksForOneProcess(const std::array<std::int64_t, 3>& cells, std::array<int, 3> given,
                                       std::int64_t most);

}  // namespace kiln::pipelines
