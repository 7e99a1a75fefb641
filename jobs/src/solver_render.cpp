// SPDX-License-Identifier: Apache-2.0
#include "kiln/jobs/solver_render.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <toml++/toml.h>
#include <unistd.h>
#if KILN_HAVE_MPI
#include <mpi.h>
#endif

#include "kiln/core/error.h"
#include "kiln/finish/finish_span.h"
#include "kiln/formats/dump.h"
#include "kiln/formats/image_io.h"
#include "kiln/jobs/decomposition.h"
#include "kiln/render/colormap.h"
#include "kiln/render/renderer.h"

namespace kiln::jobs {
namespace fs = std::filesystem;
namespace {

std::vector<int> parseTimes(const std::string& text, int available, const std::string& file) {
  std::vector<int> times;
  const auto check = [&](long t) {
    if (t < 0 || t >= available)
      throw InvalidArgument(fmt::format("{}: --time {} is out of range; the file has {} times (0..{})", file, t,
                                        available, available - 1));
    return static_cast<int>(t);
  };
  if (text == "all") {
    for (int t = 0; t < available; ++t) times.push_back(t);
    return times;
  }
  const std::size_t colon = text.find(':');
  try {
    if (colon == std::string::npos) return {check(std::stol(text))};
    const int a = check(std::stol(text.substr(0, colon))), b = check(std::stol(text.substr(colon + 1)));
    for (int t = a; t <= b; ++t) times.push_back(t);
  } catch (const std::logic_error&) {
    throw InvalidArgument(fmt::format("--time '{}': expected T, A:B or all", text));
  }
  if (times.empty()) throw InvalidArgument(fmt::format("--time '{}' selects no time", text));
  return times;
}

render::TransferFunction readColormapFile(const fs::path& path, double opacity) {
  std::ifstream in(path);
  if (!in) throw IoError(fmt::format("{}: cannot open colormap file", path.string()));
  std::vector<std::vector<float>> rows;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    std::istringstream fields(line);
    std::vector<float> row;
    float v;
    while (fields >> v) row.push_back(v);
    if (row.empty()) continue;
    if (row.size() < 3 || row.size() > 5)
      throw InvalidArgument(fmt::format("{}:{}: {} numbers; expected 'f r g b [a]' or 'r g b [a]'", path.string(), number,
                                        row.size()));
    rows.push_back(row);
  }
  // 256 rows of r g b [a] are a color table; otherwise rows are f r g b [a].
  const bool table = rows.size() == 256 && std::all_of(rows.begin(), rows.end(), [](auto& r) { return r.size() <= 4; });
  std::vector<render::TransferFunction::ColorPoint> color;
  std::vector<render::TransferFunction::OpacityPoint> alpha;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    const float f = table ? static_cast<float>(i) / 255.0f : r[0];
    const std::size_t c = table ? 0 : 1;
    if (r.size() < c + 3) throw InvalidArgument(fmt::format("{}: row {} lacks r g b", path.string(), i + 1));
    color.push_back({f, r[c], r[c + 1], r[c + 2]});
    if (r.size() == c + 4) alpha.push_back({f, r[c + 3]});
  }
  if (color.empty()) throw InvalidArgument(fmt::format("{}: no colours", path.string()));
  if (alpha.empty()) alpha = {{0, 0}, {1, static_cast<float>(opacity)}};
  return render::TransferFunction(std::move(color), std::move(alpha));
}

Vec3 domainPoint(const toml::node* node, const Box3& d, const std::string& where) {
  const toml::array* a = node ? node->as_array() : nullptr;
  if (!a || a->size() != 3) throw InvalidArgument(fmt::format("{}: expected [x, y, z] (fractions of the domain)", where));
  Vec3 f;
  for (int i = 0; i < 3; ++i) {
    const auto v = (*a)[static_cast<std::size_t>(i)].value<double>();
    if (!v) throw InvalidArgument(fmt::format("{}: element {} is not a number", where, i));
    f[i] = d.lo[i] + *v * (d.hi[i] - d.lo[i]);
  }
  return f;
}

// This process's place among the ranks of an MPI run (1 of 1 without MPI).
struct Ranks {
  int rank = 0, size = 1;
  bool distributed() const { return size > 1; }
};

Ranks currentRanks() {
  Ranks r;
#if KILN_HAVE_MPI
  int initialized = 0;
  MPI_Initialized(&initialized);
  if (initialized) {
    MPI_Comm_rank(MPI_COMM_WORLD, &r.rank);
    MPI_Comm_size(MPI_COMM_WORLD, &r.size);
  }
#endif
  return r;
}

// Every rank's sample, on every rank (for a global percentile range).
void shareSample(const Ranks& ranks, std::vector<float>& sample) {
#if KILN_HAVE_MPI
  if (!ranks.distributed()) return;
  int mine = static_cast<int>(sample.size());
  std::vector<int> counts(static_cast<std::size_t>(ranks.size)), offsets(static_cast<std::size_t>(ranks.size));
  MPI_Allgather(&mine, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
  int total = 0;
  for (int i = 0; i < ranks.size; ++i) offsets[static_cast<std::size_t>(i)] = total, total += counts[static_cast<std::size_t>(i)];
  std::vector<float> all(static_cast<std::size_t>(total));
  MPI_Allgatherv(sample.data(), mine, MPI_FLOAT, all.data(), counts.data(), offsets.data(), MPI_FLOAT, MPI_COMM_WORLD);
  sample = std::move(all);
#else
  (void)ranks, (void)sample;
#endif
}

void barrier(const Ranks& ranks) {
#if KILN_HAVE_MPI
  if (ranks.distributed()) MPI_Barrier(MPI_COMM_WORLD);
#else
  (void)ranks;
#endif
}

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

}  // namespace

View obliqueView(const Box3& d, double cell, int width, int height) {
  View v;
  v.name = "oblique";
  const Vec3 centre = 0.5 * (d.lo + d.hi);
  const double radius = 0.5 * length(d.hi - d.lo);
  v.camera.projection = Projection::Perspective;
  v.camera.verticalFovDegrees = 30;
  v.camera.lookAt = centre;
  const double fit = std::min(1.0, static_cast<double>(width) / height);
  const double distance = 1.05 * radius / std::sin(0.5 * v.camera.verticalFovDegrees * fit * std::numbers::pi / 180);
  v.camera.eye = centre + distance * normalize(Vec3{-0.55, -1.0, 0.75});
  v.camera.up = {0, 0, 1};
  v.width = width;
  v.height = height;
  v.step = 0.5 * cell;
  v.opacityUnitLength = cell;
  return v;
}

std::vector<View> loadViews(const fs::path& path, const Box3& domain, double cell, int defaultWidth, int defaultHeight,
                            const std::function<void(const std::string&)>& warn) {
  toml::table doc;
  try {
    doc = toml::parse_file(path.string());
  } catch (const toml::parse_error& e) {
    throw InvalidArgument(fmt::format("{}:{}: {}", path.string(), e.source().begin.line, e.description()));
  }
  const toml::array* list = doc["view"].as_array();
  if (!list || list->empty()) throw InvalidArgument(fmt::format("{}: no [[view]] tables", path.string()));
  static const std::set<std::string> known{"name",  "projection", "eye",       "look_at",    "up",
                                           "fov",   "height_fraction", "width", "height",   "step",
                                           "precision", "background", "near", "half_spaces", "sphere",
                                           "shells", "output", "reconstruction", "opacity_correction",
                                           "effects"};
  std::vector<View> views;
  for (std::size_t i = 0; i < list->size(); ++i) {
    const toml::table* t = (*list)[i].as_table();
    if (!t) throw InvalidArgument(fmt::format("{}: view {} is not a table", path.string(), i));
    View v = obliqueView(domain, cell, defaultWidth, defaultHeight);
    v.id = static_cast<std::uint32_t>(i);
    v.name = t->get_as<std::string>("name") ? t->get_as<std::string>("name")->get() : fmt::format("view{}", i);
    const std::string where = fmt::format("{}: view {} '{}'", path.string(), i, v.name);
    for (const auto& [key, value] : *t)
      if (!known.count(std::string(key.str())))
        warn(fmt::format("{}: unknown key '{}' ignored", where, key.str()));
    const std::string projection = t->get_as<std::string>("projection") ? t->get_as<std::string>("projection")->get() : "perspective";
    const std::optional<Projection> parsed = projectionFromString(projection);
    if (!parsed)
      throw InvalidArgument(fmt::format("{}: projection '{}'; expected {}", where, projection, projectionNames()));
    v.camera.projection = *parsed;
    v.outputPattern = (*t)["output"].value_or(std::string());
    if (t->contains("eye")) v.camera.eye = domainPoint(t->get("eye"), domain, where + ": eye");
    if (t->contains("look_at")) v.camera.lookAt = domainPoint(t->get("look_at"), domain, where + ": look_at");
    if (const toml::array* up = (*t)["up"].as_array(); up && up->size() == 3)
      v.camera.up = {(*up)[0].value_or(0.0), (*up)[1].value_or(0.0), (*up)[2].value_or(0.0)};
    v.camera.verticalFovDegrees = (*t)["fov"].value_or(v.camera.verticalFovDegrees);
    const double largest = std::max({domain.hi.x - domain.lo.x, domain.hi.y - domain.lo.y, domain.hi.z - domain.lo.z});
    v.camera.orthoHeight = (*t)["height_fraction"].value_or(1.2) * largest;
    v.width = (*t)["width"].value_or(defaultWidth);
    v.height = (*t)["height"].value_or(defaultHeight);
    v.step = (*t)["step"].value_or(0.5) * cell;
    v.nearDistance = (*t)["near"].value_or(0.0);
    const std::string precision = (*t)["precision"].value_or(std::string("f16"));
    if (precision == "u8") v.precision = PixelPrecision::U8;
    else if (precision == "u16") v.precision = PixelPrecision::U16;
    else if (precision == "f16") v.precision = PixelPrecision::F16;
    else if (precision == "f32") v.precision = PixelPrecision::F32;
    else throw InvalidArgument(fmt::format("{}: precision '{}'; expected u8, u16, f16 or f32", where, precision));
    if (const toml::array* bg = (*t)["background"].as_array(); bg && bg->size() == 3)
      v.background = {static_cast<float>((*bg)[0].value_or(0.0)), static_cast<float>((*bg)[1].value_or(0.0)),
                      static_cast<float>((*bg)[2].value_or(0.0)), 1.0f};
    // Clipping: half_spaces = [{normal = [..], point = [..]}], sphere = {centre = [..], inner = r, outer = r},
    // shells = [r0, r1, ...]; radii are fractions of the domain's largest side.
    if (const toml::array* hs = (*t)["half_spaces"].as_array()) {
      for (std::size_t h = 0; h < hs->size(); ++h) {
        const toml::table* ht = (*hs)[h].as_table();
        if (!ht) throw InvalidArgument(fmt::format("{}: half_spaces[{}] is not a table {{normal, point}}", where, h));
        const toml::array* n = (*ht)["normal"].as_array();
        if (!n || n->size() != 3) throw InvalidArgument(fmt::format("{}: half_spaces[{}].normal: expected [x, y, z]", where, h));
        v.halfSpaces.push_back({{(*n)[0].value_or(0.0), (*n)[1].value_or(0.0), (*n)[2].value_or(0.0)},
                                domainPoint(ht->get("point"), domain, fmt::format("{}: half_spaces[{}].point", where, h))});
      }
    }
    if (const toml::table* sphere = (*t)["sphere"].as_table()) {
      v.sphereClip.centre = domainPoint(sphere->get("centre"), domain, where + ": sphere.centre");
      v.sphereClip.innerRadius = (*sphere)["inner"].value_or(0.0) * largest;
      if (const auto outer = (*sphere)["outer"].value<double>()) v.sphereClip.outerRadius = *outer * largest;
    }
    if (const toml::array* shells = (*t)["shells"].as_array())
      for (const auto& r : *shells) v.shellRadii.push_back(r.value_or(0.0) * largest);
    // reconstruction = "trilinear" | "nearest" | "cubic-bspline"; opacity_correction = true;
    // effects = {shading = true, light = [x, y, z] (omit: headlight), depth_cue = 0.5, mip = true, highlight = 0.01}
    const std::string reconstruction = (*t)["reconstruction"].value_or(std::string("trilinear"));
    bool knownReconstruction = false;
    for (Reconstruction r : {Reconstruction::Trilinear, Reconstruction::Nearest, Reconstruction::CubicBSpline})
      if (reconstruction == toString(r)) v.reconstruction = r, knownReconstruction = true;
    if (!knownReconstruction)
      throw InvalidArgument(fmt::format("{}: reconstruction '{}'; expected trilinear, nearest or cubic-bspline", where,
                                        reconstruction));
    v.opacityCorrection = (*t)["opacity_correction"].value_or(true);
    if (const toml::table* fx = (*t)["effects"].as_table()) {
      Effects& e = v.effects;
      e.shading = (*fx)["shading"].value_or(false);
      if (const toml::array* light = (*fx)["light"].as_array(); light && light->size() == 3) {
        e.headlight = false;
        e.lightDirection = {(*light)[0].value_or(0.0), (*light)[1].value_or(0.0), (*light)[2].value_or(0.0)};
      }
      e.depthCue = static_cast<float>((*fx)["depth_cue"].value_or(0.0));
      if (e.depthCue > 0) {  // fades across the domain, seen from the eye
        const double d = length(v.camera.eye - 0.5 * (domain.lo + domain.hi));
        e.cueNear = std::max(0.0, d - 0.5 * largest), e.cueFar = d + 0.5 * largest;
      }
      e.maximumIntensity = (*fx)["mip"].value_or(false);
      e.highlightWidth = (*fx)["highlight"].value_or(0.0) * largest;
      for (const auto& [key, value] : *fx)
        if (!std::set<std::string>{"shading", "light", "depth_cue", "mip", "highlight"}.count(std::string(key.str())))
          warn(fmt::format("{}: effects: unknown key '{}' ignored", where, key.str()));
    }
    try {
      validate(v);
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(fmt::format("{}: {}", path.string(), e.what()));
    }
    views.push_back(v);
  }
  return views;
}

SolverRenderSummary renderSolverOutput(const SolverRenderOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  const auto say = [&](const std::string& line) {
    if (o.progress) o.progress(line);
  };
  if (o.dumpRoot.empty() && o.image.empty()) throw InvalidArgument("kiln render needs --out DUMPDIR, --image FILE, or both");
  const auto file = formats::SolverFile::open(o.input, o.order);
  SolverRenderSummary s;
  s.grid = file->describe(o.variable);
  for (const std::string& note : s.grid.notes) say(fmt::format("{}: {}", o.input, note));
  s.times = parseTimes(o.times, s.grid.times, o.input);
  std::array<double, 3> h = o.spacing.value_or(s.grid.spacing);
  h[2] *= o.verticalScale;
  const render::GridFrame grid{{0, 0, 0}, {h[0], h[1], h[2]}};
  const Box3 domain{{0, 0, 0},
                    {h[0] * static_cast<double>(s.grid.cells[0]), h[1] * static_cast<double>(s.grid.cells[1]),
                     h[2] * static_cast<double>(s.grid.cells[2])}};
  const double cell = std::min({h[0], h[1], h[2]});
  s.views = o.viewsFile.empty() ? std::vector<View>{obliqueView(domain, cell, o.width, o.height)}
                                : loadViews(o.viewsFile, domain, cell, o.width, o.height, say);

  // Bricks as solver ranks would own them; one in memory at a time. Under
  // mpirun each rank owns one brick and reads only its hyperslab + ghosts.
  const Ranks ranks = currentRanks();
  std::array<int, 3> parts = o.bricks;
  if (ranks.distributed()) {
    if (parts[0] > 0 && parts[0] * parts[1] * parts[2] != ranks.size)
      throw InvalidArgument(fmt::format("--bricks {}x{}x{} makes {} bricks; under mpirun it must make one per rank ({})",
                                        parts[0], parts[1], parts[2], parts[0] * parts[1] * parts[2], ranks.size));
    if (parts[0] == 0) parts = bricksForRanks(ranks.size, s.grid.cells);
  }
  AxisCuts cuts;
  for (int a = 0; a < 3; ++a) {
    if (parts[a] <= 0) parts[a] = static_cast<int>((s.grid.cells[a] + 95) / 96);
    cuts[a] = evenCuts(s.grid.cells[a], parts[a]);
  }
  s.bricks = parts;
  const std::vector<BrickExtent> extents = decompose(cuts);
  std::vector<std::size_t> mine;
  for (std::size_t b = 0; b < extents.size(); ++b)
    if (!ranks.distributed() || static_cast<int>(b) == ranks.rank) mine.push_back(b);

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
    shareSample(ranks, sample);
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
  const float top = static_cast<float>(std::clamp(o.opacity, 0.0, 1.0));
  if (!o.colormapFile.empty()) {
    transfer = readColormapFile(o.colormapFile, top);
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
    if (ranks.distributed()) throw InvalidArgument("under mpirun, kiln render needs --out DUMPDIR (a folder every rank sees)");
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

  const auto renderer = render::createRenderer("raycast");
  std::vector<float> cells;
  for (std::size_t ti = 0; ti < s.times.size(); ++ti) {
    const int t = s.times[ti];
    for (std::size_t b : mine) {
      file->read(o.variable, t, extents[b].origin, extents[b].size, 1, cells);
      transform(cells);
      render::Brick brick;
      brick.id = static_cast<std::uint32_t>(b);
      brick.cells = render::Float32Cells{cells.data(), static_cast<float>(low), static_cast<float>(high), &transfer};
      brick.size = extents[b].size;
      brick.ghostWidth = 1;
      brick.cellOrigin = extents[b].origin;
      brick.grid = grid;
      formats::DumpContents dump;
      dump.header = {static_cast<std::uint64_t>(t), static_cast<std::uint32_t>(b), static_cast<std::uint32_t>(extents.size())};
      dump.views = s.views;
      for (const View& v : s.views)
        for (PartialPlane& p : render::renderLayers(*renderer, brick, v, o.threads)) dump.partials.push_back(std::move(p));
      formats::writeDumpFile(formats::dumpFilePath(root, static_cast<std::uint64_t>(t), brick.id), dump);
    }
    say(fmt::format("[{}/{}] time {}: {} bricks x {} views rendered", ti + 1, s.times.size(), t, extents.size(),
                    s.views.size()));
  }

  barrier(ranks);  // every rank's dumps are published before the finish
  if (!o.image.empty() && ranks.rank == 0) {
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

}  // namespace kiln::jobs
