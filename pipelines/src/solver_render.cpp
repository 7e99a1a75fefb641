// SPDX-License-Identifier: Apache-2.0
#include "kiln/pipelines/solver_render.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <unistd.h>

#include "kiln/core/error.h"
#include "kiln/core/whole_numbers.h"
#include "kiln/finish/finish_span.h"
#include "kiln/formats/dump_folder.h"
#include "kiln/formats/dump_writer.h"
#include "kiln/insitu/session.h"
#include "kiln/jobs/mpi_session.h"
#include "kiln/formats/image_io.h"
#include "kiln/scenes/decomposition.h"
#include "kiln/formats/colormap_file.h"
#include "kiln/formats/views_file.h"
#include "kiln/render/colormap.h"

namespace kiln::pipelines {
namespace fs = std::filesystem;
using namespace kiln::scenes;
namespace {

std::vector<int> parseTimes(const std::string& text, int available, const std::string& file) {
  std::vector<int> times;
  if (text == "all") {
    for (int t = 0; t < available; ++t) times.push_back(t);
    return times;
  }
  const std::vector<std::string_view> fields = splitFields(text, ':');
  const auto index = [&](std::string_view field) {
    const std::optional<std::int64_t> t = fields.size() <= 2 ? wholeInteger(field) : std::nullopt;
    if (!t) throw InvalidArgument(fmt::format("--time '{}': expected T, A:B or all, with whole numbers T, A, B", text));
    if (*t < 0 || *t >= available)
      throw InvalidArgument(fmt::format("{}: --time {} is out of range; the file has {} times (0..{})", file, *t,
                                        available, available - 1));
    return static_cast<int>(*t);
  };
  const int a = index(fields.front()), b = index(fields.back());
  for (int t = a; t <= b; ++t) times.push_back(t);
  if (times.empty()) throw InvalidArgument(fmt::format("--time '{}' selects no time", text));
  return times;
}

constexpr std::size_t kMostBricksPerProcess = 4096;

// Splits `ranks` bricks over the axes in proportion to the grid (as MPI_Dims_create would).
std::array<int, 3> bricksForRanks(int ranks, const std::array<std::int64_t, 3>& cells) {
  std::array<int, 3> dims{1, 1, 1};
  int left = ranks;
  for (int f = 2; left > 1;) {
    if (left % f != 0) {
      ++f;
      continue;
    }
    // Give the factor to the axis with the most cells per brick.
    int axis = 0;
    for (int a = 1; a < 3; ++a)
      if (static_cast<double>(cells[a]) / dims[a] > static_cast<double>(cells[axis]) / dims[axis]) axis = a;
    dims[axis] *= f;
    left /= f;
  }
  return dims;
}

// The faces of cells [origin - ghost, origin + size + ghost] of an axis,
// extrapolated with the edge cells' widths beyond the grid.
std::vector<double> facesOfBrick(const std::vector<double>& faces, std::int64_t origin, int size, int ghost) {
  const auto n = static_cast<std::int64_t>(faces.size());
  std::vector<double> out;
  for (std::int64_t i = origin - ghost; i <= origin + size + ghost; ++i) {
    if (i < 0) out.push_back(faces[0] - static_cast<double>(-i) * (faces[1] - faces[0]));
    else if (i >= n) out.push_back(faces[static_cast<std::size_t>(n - 1)] + static_cast<double>(i - n + 1) * (faces[static_cast<std::size_t>(n - 1)] - faces[static_cast<std::size_t>(n - 2)]));
    else out.push_back(faces[static_cast<std::size_t>(i)]);
  }
  return out;
}

}  // namespace

namespace {

// What the options ask of the mapping from values to colours, checked before
// any file is read: a value quietly clamped or nudged would give an image
// that is not the one asked for.
void checkScaling(const SolverRenderOptions& o) {
  const Scaling& sc = o.scaling;
  if (sc.mode != Scaling::Mode::Symmetric && sc.low && sc.high && !(*sc.low < *sc.high))
    throw InvalidArgument(fmt::format("--{} {}:{}: expected LOW < HIGH", sc.mode == Scaling::Mode::Log ? "log" : "range",
                                      *sc.low, *sc.high));
  if (!(sc.lowPercentile >= 0 && sc.lowPercentile < sc.highPercentile && sc.highPercentile <= 100))
    throw InvalidArgument(fmt::format("--percentiles {}:{}: expected 0 <= LOW < HIGH <= 100", sc.lowPercentile,
                                      sc.highPercentile));
  if (!(o.opacity >= 0 && o.opacity <= 1))
    throw InvalidArgument(fmt::format("--opacity {}: expected an opacity per cell in [0, 1]", o.opacity));
  if (!(o.verticalScale > 0 && std::isfinite(o.verticalScale)))
    throw InvalidArgument(fmt::format("--vertical-scale {}: expected a finite factor > 0", o.verticalScale));
}

}  // namespace

std::array<int, 3> bricksForOneProcess(const std::array<std::int64_t, 3>& cells, std::array<int, 3> given,
                                       std::int64_t most) {
  const std::int64_t longest = std::max({cells[0], cells[1], cells[2]});
  for (std::int64_t side = 96;; side *= 2) {
    std::array<int, 3> parts = given;
    std::int64_t bricks = 1;
    for (int a = 0; a < 3; ++a) {
      if (parts[a] <= 0) parts[a] = static_cast<int>((cells[a] + side - 1) / side);
      bricks *= parts[a];
    }
    if (bricks <= most || side >= longest) return parts;
  }
}

SolverRenderSummary renderSolverOutput(const SolverRenderOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  const auto say = [&](const std::string& line) {
    if (o.progress) o.progress(line);
  };
  if (o.dumpRoot.empty() && o.image.empty()) throw InvalidArgument("kiln render needs --out DUMPDIR, --image FILE, or both");
  checkScaling(o);
  const auto file = formats::SolverFile::open(o.input, o.order);
  SolverRenderSummary s;
  s.grid = file->describe(o.variable);
  for (const std::string& note : s.grid.notes) say(fmt::format("{}: {}", o.input, note));
  s.times = parseTimes(o.times, s.grid.times, o.input);
  std::array<double, 3> h = o.spacing.value_or(s.grid.spacing);
  h[2] *= o.verticalScale;
  const render::GridFrame grid{{0, 0, 0}, {h[0], h[1], h[2]}};
  // Stretched axes keep their faces (from 0, like the uniform ones), unless --spacing says otherwise.
  std::array<std::vector<double>, 3> faces;
  if (o.spacing) {
    if (!s.grid.faces[0].empty() || !s.grid.faces[1].empty() || !s.grid.faces[2].empty())
      say(fmt::format("{}: --spacing given: stretched axes rendered as uniform cells", o.input));
  } else {
    for (int a = 0; a < 3; ++a)
      for (double f : s.grid.faces[static_cast<std::size_t>(a)])
        faces[static_cast<std::size_t>(a)].push_back((f - s.grid.faces[static_cast<std::size_t>(a)].front()) *
                                                    (a == 2 ? o.verticalScale : 1.0));
  }
  Box3 domain{{0, 0, 0}, {}};
  for (int a = 0; a < 3; ++a)
    domain.hi[a] = faces[static_cast<std::size_t>(a)].empty() ? h[a] * static_cast<double>(s.grid.cells[a])
                                                             : faces[static_cast<std::size_t>(a)].back();
  // Steps follow the mean spacing (a stretched axis's thinnest cells may be much thinner).
  const double cell = std::min({h[0], h[1], h[2]});
  s.views = o.viewsFile.empty() ? std::vector<View>{formats::obliqueView(domain, cell, o.width, o.height)}
                                : formats::loadViews(o.viewsFile, domain, cell, o.width, o.height, say);

  // Bricks as solver ranks would own them; one in memory at a time. Under
  // mpirun each rank owns one brick and reads only its hyperslab + ghosts.
  const jobs::MpiSession single{jobs::MpiSession::SingleProcess{}};
  const jobs::MpiSession& ranks = o.mpi ? *o.mpi : single;
  const bool distributed = ranks.size() > 1;
  std::array<int, 3> parts = o.bricks;
  if (distributed) {
    const std::int64_t bricks = std::int64_t{parts[0]} * parts[1] * parts[2];
    if (parts[0] > 0 && bricks != ranks.size())
      throw InvalidArgument(fmt::format("--bricks {}x{}x{} makes {} bricks; under mpirun it must make one per rank ({})",
                                        parts[0], parts[1], parts[2], bricks, ranks.size()));
    if (parts[0] == 0) parts = bricksForRanks(ranks.size(), s.grid.cells);
  }
  parts = bricksForOneProcess(s.grid.cells, parts, static_cast<std::int64_t>(kMostBricksPerProcess));
  // Each brick is written as its solver rank would, by a writer with its own
  // thread: beyond a few thousand a process runs out of threads mid-render.
  // Counted before the bricks are listed (a split of 10^9 would not fit).
  const std::int64_t inProcess = distributed ? 1 : std::int64_t{parts[0]} * parts[1] * parts[2];
  if (inProcess > static_cast<std::int64_t>(kMostBricksPerProcess))
    throw InvalidArgument(fmt::format("--bricks {}x{}x{} makes {} bricks in one process; expected at most {} (each has "
                                      "its own dump writer, as a solver rank would): use fewer, or run under mpirun",
                                      parts[0], parts[1], parts[2], inProcess, kMostBricksPerProcess));
  AxisCuts cuts;
  for (int a = 0; a < 3; ++a) cuts[a] = evenCuts(s.grid.cells[a], parts[a]);
  s.bricks = parts;
  const std::vector<BrickExtent> extents = decompose(cuts);
  std::vector<std::size_t> mine;
  for (std::size_t b = 0; b < extents.size(); ++b)
    if (!distributed || static_cast<int>(b) == ranks.rank()) mine.push_back(b);

  const bool logScale = o.scaling.mode == Scaling::Mode::Log;
  const auto transform = [&](std::vector<float>& cells) {
    if (!logScale) return;
    for (float& v : cells) v = v > 0 ? std::log10(v) : std::numeric_limits<float>::quiet_NaN();
  };

  // The value range: given, or from percentiles of a strided sample of the first time.
  double low = 0, high = 1;
  const bool haveRange = o.scaling.low && o.scaling.high;
  if (o.scaling.mode == Scaling::Mode::Range && !haveRange)
    throw InvalidArgument("--range needs LOW:HIGH");
  if (haveRange) {
    low = *o.scaling.low, high = *o.scaling.high;
    if (logScale) {
      if (!(low > 0 && high > 0)) throw InvalidArgument(fmt::format("--log range {}:{}: expected positive values", low, high));
      low = std::log10(low), high = std::log10(high);
    }
  } else if (o.scaling.mode == Scaling::Mode::Symmetric && o.scaling.high) {
    high = std::abs(*o.scaling.high), low = -high;
  } else {
    std::vector<float> sample, cells;
    for (std::size_t b : mine) {
      const BrickExtent& e = extents[b];
      file->read(o.variable, s.times.front(), e.origin, e.size, 0, cells);
      transform(cells);
      const std::size_t stride = std::max<std::size_t>(1, cells.size() / 20000);
      for (std::size_t i = 0; i < cells.size(); i += stride)
        if (std::isfinite(cells[i]))
          sample.push_back(o.scaling.mode == Scaling::Mode::Symmetric ? std::abs(cells[i]) : cells[i]);
    }
    sample = ranks.allGather(sample);
    if (sample.empty())
      throw InvalidArgument(fmt::format("{}: {} at time {} has no valid value (all missing, NaN{})", o.input, o.variable,
                                        s.times.front(), logScale ? " or not positive" : ""));
    const auto percentile = [&](double p) {
      const auto k = static_cast<std::size_t>(std::clamp(p / 100.0, 0.0, 1.0) * static_cast<double>(sample.size() - 1));
      std::nth_element(sample.begin(), sample.begin() + static_cast<long>(k), sample.end());
      return static_cast<double>(sample[k]);
    };
    if (o.scaling.mode == Scaling::Mode::Symmetric) {
      high = percentile(o.scaling.highPercentile), low = -high;
    } else {
      low = percentile(o.scaling.lowPercentile);
      high = percentile(o.scaling.highPercentile);
    }
  }
  if (!(high > low)) high = low + (std::abs(low) > 0 ? std::abs(low) * 1e-6 : 1e-6);
  s.valueLow = low, s.valueHigh = high;

  // Colour: named or from a file; opacity rises with f (with |f - 1/2| for symmetric fields).
  render::TransferFunction transfer = render::TransferFunction::ramp(1);
  const auto top = static_cast<float>(o.opacity);  // in [0, 1] (checkScaling)
  if (!o.colormapFile.empty()) {
    transfer = formats::readColormapFile(o.colormapFile, top);
  } else {
    const std::string name = o.scaling.mode == Scaling::Mode::Symmetric && o.colormap == "viridis" ? "coolwarm" : o.colormap;
    std::vector<render::TransferFunction::OpacityPoint> alpha =
        o.scaling.mode == Scaling::Mode::Symmetric
            ? std::vector<render::TransferFunction::OpacityPoint>{{0, top}, {0.5f, 0}, {1, top}}
            : std::vector<render::TransferFunction::OpacityPoint>{{0, 0}, {1, top}};
    transfer = render::TransferFunction(render::namedColormap(name), std::move(alpha));
  }
  say(fmt::format("{} {}: {}x{}x{} cells ({}), {} bricks, range [{:g}, {:g}]{}", o.input, o.variable, s.grid.cells[0],
                  s.grid.cells[1], s.grid.cells[2], s.grid.conventions, extents.size(), low, high, logScale ? " (log10)" : ""));

  // Dumps go to the given folder, or a temporary one for --image alone.
  fs::path root = o.dumpRoot;
  const bool temporaryRoot = root.empty();
  if (temporaryRoot) {
    if (distributed) throw InvalidArgument("under mpirun, kiln render needs --out DUMPDIR (a folder every rank sees)");
    std::string pattern = (fs::temp_directory_path() / "kiln-render-XXXXXX").string();
    if (!mkdtemp(pattern.data())) throw IoError("cannot create a temporary dump folder");
    root = pattern;
  }
  struct RemoveTemporary {
    const fs::path& root;
    bool active;
    ~RemoveTemporary() {
      std::error_code ec;
      if (active) fs::remove_all(root, ec);
    }
  } cleanup{root, temporaryRoot};

  // Each brick as a solver rank writes it: its own session (the renderer
  // each view names), encoded and written in the background.
  std::vector<std::unique_ptr<insitu::Session>> sessions;
  for (std::size_t b : mine) {
    formats::DumpWriterOptions writer;
    writer.root = root;
    writer.writerIndex = static_cast<std::uint32_t>(b);
    writer.writerCount = static_cast<std::uint32_t>(extents.size());
    writer.encode = o.encode;
    sessions.push_back(std::make_unique<insitu::Session>(std::make_unique<formats::DumpWriter>(writer),
                                                         insitu::SessionOptions{.threads = o.threads}));
  }
  const auto check = [](const formats::WriteStatus& status) {
    if (!status.ok()) throw IoError(status.error);
  };
  std::vector<float> cells;
  std::array<std::vector<double>, 3> coordinates;
  for (std::size_t ti = 0; ti < s.times.size(); ++ti) {
    const int t = s.times[ti];
    for (std::size_t i = 0; i < mine.size(); ++i) {
      const std::size_t b = mine[i];
      file->read(o.variable, t, extents[b].origin, extents[b].size, 1, cells);
      transform(cells);
      render::Brick brick;
      brick.id = static_cast<std::uint32_t>(b);
      brick.cells = render::Float32Cells{cells.data(), static_cast<float>(low), static_cast<float>(high), &transfer};
      brick.size = extents[b].size;
      brick.ghostWidth = 1;
      brick.cellOrigin = extents[b].origin;
      brick.grid = grid;
      for (int a = 0; a < 3; ++a)
        if (!faces[static_cast<std::size_t>(a)].empty()) {
          coordinates[static_cast<std::size_t>(a)] = facesOfBrick(faces[static_cast<std::size_t>(a)], extents[b].origin[a],
                                                                  extents[b].size[a], 1);
          brick.coordinates[a] = coordinates[static_cast<std::size_t>(a)].data();
        }
      insitu::Session& session = *sessions[i];
      session.beginDump(static_cast<std::uint64_t>(t));
      for (const View& v : s.views) session.render(v, brick);
      check(session.endDump());
    }
    say(fmt::format("[{}/{}] time {}: {} bricks x {} views rendered", ti + 1, s.times.size(), t, extents.size(),
                    s.views.size()));
  }
  for (const auto& session : sessions) check(session->close());

  ranks.barrier();  // every rank's dumps are published before the finish
  if (!o.image.empty() && ranks.rank() == 0) {
    // The first view of each time, finished straight into the image (NAME.NNNNNN.ext for several times).
    finish::FinishOptions f;
    f.dumpRoot = root;
    f.onStep = [&](std::uint64_t dump, const std::vector<finish::FinishedImage>& images) {
      if (images.empty()) return;
      fs::path out = o.image;
      if (s.times.size() > 1)
        out = o.image.parent_path() / fmt::format("{}.{:06}{}", o.image.stem().string(), dump, o.image.extension().string());
      formats::writeImage(out, *images.front().image);
      s.images.push_back(out);
    };
    const finish::FinishSummary finished = finish::finishSpan(f);
    if (!finished.ok()) throw Error(finished.failures.front());
  }
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return s;
}

}  // namespace kiln::pipelines
