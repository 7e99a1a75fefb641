// SPDX-License-Identifier: Apache-2.0
#include "kiln/jobs/job_plan.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include <fmt/format.h>
#include <omp.h>
#include <toml++/toml.h>
#include <unistd.h>

#include "kiln/core/atomic_file.h"
#include "kiln/core/error.h"
#include "kiln/finish/composite.h"
#include "kiln/formats/dump.h"
#include "kiln/formats/image_io.h"

namespace kiln::jobs {
namespace {

double bytesPerChannel(PixelPrecision p) {
  return p == PixelPrecision::U8 ? 1 : p == PixelPrecision::F32 ? 4 : 2;
}

// A partial like a brick's: a soft blob of colour fading to transparent edges.
PartialPlane samplePartial(int side) {
  PartialPlane p;
  p.rect = {0, 0, side, side};
  for (int y = 0; y < side; ++y)
    for (int x = 0; x < side; ++x) {
      const double u = (x + 0.5) / side - 0.5, v = (y + 0.5) / side - 0.5;
      const float a = static_cast<float>(std::max(0.0, 0.9 - 3.2 * (u * u + v * v)) * (0.8 + 0.2 * std::sin(9 * u + 5 * v)));
      p.pixels.push_back({a * 0.9f, a * static_cast<float>(0.5 + 0.4 * std::sin(7 * v)), a * 0.3f, a});
    }
  return p;
}

template <typename F>
double bestSeconds(F&& run, int repeats) {
  double best = 1e30;
  for (int i = 0; i < repeats; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    run();
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return best;
}

// The measurement writes its PNG files in $TMPDIR (else /tmp): a folder
// missing or not writable is named, not left to end the plan as an
// unexpected filesystem_error.
std::filesystem::path measurementFolder() {
  std::error_code ec;
  std::filesystem::path folder = std::filesystem::temp_directory_path(ec);
  if (!ec && ::access(folder.c_str(), W_OK | X_OK) != 0) ec.assign(errno, std::generic_category());
  if (!ec) return folder;
  const char* tmpdir = std::getenv("TMPDIR");
  const std::string path = tmpdir ? tmpdir : folder.string();
  throw IoError(fmt::format("{} {}: {}; expected a writable folder for the rate measurement's temporary PNG files",
                            tmpdir ? "$TMPDIR" : "temporary folder", path, ec.message()));
}

}  // namespace

MeasuredRates measureRates(PixelPrecision precision) {
  // Where the PNG rates are measured, asked first: a bad $TMPDIR fails at once.
  const std::filesystem::path png = measurementFolder() / fmt::format("kiln-plan-{}.png", ::getpid());
  MeasuredRates r;
  View view;
  view.width = view.height = 512;
  view.precision = precision;
  const PartialPlane partial = samplePartial(512);
  const double rawBytes = 512.0 * 512 * 4 * bytesPerChannel(precision);
  std::vector<std::byte> record;
  r.encodeBytesPerSecond = rawBytes / bestSeconds([&] { record = formats::encodePartialRecord(partial, view, {}); }, 3);
  r.storedOverRaw = static_cast<double>(record.size()) / rawBytes;
  const std::vector<std::byte> file = formats::assembleDump({}, {formats::encodeViewRecord(view), record});
  const formats::DumpReader reader(file, "plan");
  const formats::IndexEntry entry = reader.index().back();
  PartialPlane decoded;
  // As a finish decodes: into the same buffer, partial after partial. A
  // decode takes about a millisecond: the best of many is stable.
  r.decodeBytesPerSecond = rawBytes / bestSeconds([&] { reader.readPartialInto(entry, decoded); }, 25);
  RgbaImage target(512, 512);
  r.compositeBytesPerSecond =
      512.0 * 512 * 16 * 8 / bestSeconds([&] {
        for (int i = 0; i < 8; ++i)
          for (int y = 0; y < 512; ++y) finish::accumulateBehind(&target.at(0, y), &partial.at(0, y), 512);
      }, 3);
  // One pass per partial, as the finish composites from a dump: one thread,
  // so the feed takes its tile-at-a-time path whatever the partial's size.
  {
    const finish::DumpFeed feed({{&reader, entry, reader.footprintOf(entry)}}, precision);
    PartialPlane into;
    into.rect = {0, 0, 512, 512};
    into.pixels.assign(512 * 512, PremultipliedRgba{});
    PartialPlane scratch;
    struct OneThread {  // restored however the measurement ends
      int threads = omp_get_max_threads();
      OneThread() { omp_set_num_threads(1); }
      ~OneThread() { omp_set_num_threads(threads); }
    } oneThread;
    r.decodeCompositeBytesPerSecond = rawBytes / bestSeconds([&] { feed.compositeBehind(0, into, scratch); }, 25);
  }
  // PNG files at two sizes: what each file costs (create, fsync, rename)
  // apart from what each pixel costs, so a plan of 4096x2048 images is not
  // charged a 512x512 file's overhead per quarter-megapixel.
  const auto pngSeconds = [&](int side) {
    const PartialPlane blob = side == 512 ? partial : samplePartial(side);
    RgbaImage image(side, side);
    for (std::size_t i = 0; i < image.pixels.size(); ++i) image.pixels[i] = over(blob.pixels[i], {0, 0, 0, 1});
    return bestSeconds([&] { formats::writeImage(png, image); }, 3);
  };
  const double small = pngSeconds(512), large = pngSeconds(1536);
  const double smallPixels = 512.0 * 512, largePixels = 1536.0 * 1536;
  const double perPixel = std::max((large - small) / (largePixels - smallPixels), large / largePixels / 4);
  r.pngPixelsPerSecond = 1 / perPixel;
  r.pngSecondsPerImage = std::max(0.0, small - smallPixels * perPixel);
  std::error_code ec;
  std::filesystem::remove(png, ec);
  return r;
}

std::filesystem::path ratesCacheFolder() {
  if (const char* dir = std::getenv("KILN_CACHE_DIR"); dir && *dir) return dir;
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg) return std::filesystem::path(xdg) / "kiln";
  if (const char* home = std::getenv("HOME"); home && *home) return std::filesystem::path(home) / ".cache" / "kiln";
  return {};
}

namespace {

// What the rates depend on: the CPU and the code that was measured.
std::string ratesKey(PixelPrecision precision) {
  std::string cpu = "unknown CPU";
  std::ifstream info("/proc/cpuinfo");
  for (std::string line; std::getline(info, line);)
    if (line.rfind("model name", 0) == 0) {
      cpu = line.substr(line.find(':') + 2);
      break;
    }
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  const auto size = ec ? 0 : std::filesystem::file_size(exe, ec);
  const auto mtime = ec ? 0 : std::filesystem::last_write_time(exe, ec).time_since_epoch().count();
  return fmt::format("{} | {} | {} bytes | {} | {}", cpu, exe.string(), size, mtime, toString(precision));
}

std::optional<MeasuredRates> readRates(const std::filesystem::path& file, const std::string& key) {
  try {
    const toml::table t = toml::parse_file(file.string());
    if (t["key"].value_or(std::string()) != key) return std::nullopt;
    MeasuredRates r;
    r.encodeBytesPerSecond = t["encode_bytes_per_second"].value_or(0.0);
    r.decodeBytesPerSecond = t["decode_bytes_per_second"].value_or(0.0);
    r.compositeBytesPerSecond = t["composite_bytes_per_second"].value_or(0.0);
    r.decodeCompositeBytesPerSecond = t["decode_composite_bytes_per_second"].value_or(0.0);
    r.pngPixelsPerSecond = t["png_pixels_per_second"].value_or(0.0);
    r.pngSecondsPerImage = t["png_seconds_per_image"].value_or(-1.0);
    r.storedOverRaw = t["stored_over_raw"].value_or(0.0);
    // TOML spells inf and nan, and an infinite rate would plan work of no
    // time: such a file is measured again, as a damaged one is.
    const auto positive = [](double v) { return std::isfinite(v) && v > 0; };
    const bool valid = positive(r.encodeBytesPerSecond) && positive(r.decodeBytesPerSecond) &&
                       positive(r.compositeBytesPerSecond) && positive(r.decodeCompositeBytesPerSecond) &&
                       positive(r.pngPixelsPerSecond) && std::isfinite(r.pngSecondsPerImage) &&
                       r.pngSecondsPerImage >= 0 && positive(r.storedOverRaw);
    return valid ? std::optional(r) : std::nullopt;
  } catch (const toml::parse_error&) {
    return std::nullopt;  // damaged: measured again and rewritten
  }
}

}  // namespace

MeasuredRates cachedRates(PixelPrecision precision, bool remeasure, std::string* note) {
  const std::filesystem::path folder = ratesCacheFolder();
  const std::filesystem::path file = folder.empty() ? folder : folder / fmt::format("rates-{}.toml", toString(precision));
  const std::string key = ratesKey(precision);
  std::error_code missing;
  if (!remeasure && !file.empty() && std::filesystem::exists(file, missing))
    if (const std::optional<MeasuredRates> kept = readRates(file, key)) {
      if (note) *note = fmt::format("rates measured earlier on this machine, kept in {} (--measure measures again)", file.string());
      return *kept;
    }
  const MeasuredRates r = measureRates(precision);
  std::string where = "not kept: no cache folder (set KILN_CACHE_DIR)";
  if (!file.empty()) {
    toml::table t{{"key", key},
                  {"encode_bytes_per_second", r.encodeBytesPerSecond},
                  {"decode_bytes_per_second", r.decodeBytesPerSecond},
                  {"composite_bytes_per_second", r.compositeBytesPerSecond},
                  {"decode_composite_bytes_per_second", r.decodeCompositeBytesPerSecond},
                  {"png_pixels_per_second", r.pngPixelsPerSecond},
                  {"png_seconds_per_image", r.pngSecondsPerImage},
                  {"stored_over_raw", r.storedOverRaw}};
    std::ostringstream text;
    text << "# kiln jobs plan: per-core rates of this machine and build (kiln jobs plan --measure redoes them)\n" << t
         << "\n";
    try {
      std::filesystem::create_directories(folder);
      const std::string s = text.str();
      writeFileAtomically(file, std::as_bytes(std::span(s.data(), s.size())));
      where = "kept in " + file.string() + " for the next plan";
    } catch (const std::exception& e) {
      where = fmt::format("not kept: {}", e.what());
    }
  }
  if (note) *note = fmt::format("rates measured now, {}", where);
  return r;
}

void checkRunShape(const RunShape& shape) {
  if (shape.ranks < 1 || shape.teams < 1 || shape.teams > shape.ranks)
    throw InvalidArgument(fmt::format("--ranks {} --teams {}: expected --ranks of at least 1 and --teams from 1 to "
                                      "--ranks (each team writes the files of one or more ranks)",
                                      shape.ranks, shape.teams));
  for (int p : shape.finishRanks)
    if (p < 1) throw InvalidArgument(fmt::format("--finish-ranks: {} finish ranks; expected at least 1", p));
}

PlanResult planRun(const RunShape& shape, const MeasuredRates& rates) {
  checkRunShape(shape);
  PlanResult plan;
  plan.filesPerDump = shape.teams;
  const double perPixel = 4 * bytesPerChannel(shape.precision);
  double largestTarget = 0, largestPartial = 0;
  for (const PlannedView& v : shape.views) {
    const double pixels = static_cast<double>(v.width) * v.height;
    const double depth = v.depth > 0 ? v.depth : v.layers > 1 ? 1.5 : std::cbrt(static_cast<double>(shape.ranks));
    // Each brick's footprint is about pixels * depth / ranks, stored in 16^2
    // tiles: edge tiles add ((side + 16) / side)^2.
    const double footprint = std::max(1.0, pixels * depth / static_cast<double>(shape.ranks));
    const double side = std::sqrt(footprint);
    const double stored = pixels * depth * std::pow((side + 16) / side, 2);
    const double layerViews = static_cast<double>(v.layers) * v.count;
    plan.partialPixels += stored * layerViews;
    plan.dumpBytes += stored * layerViews * perPixel * rates.storedOverRaw + 120.0 * shape.ranks * layerViews;
    plan.images += static_cast<long long>(v.layers) * v.count;  // two ints: their product may not fit one
    largestTarget = std::max(largestTarget, pixels * 16);
    largestPartial = std::max(largestPartial, std::min(pixels, (side + 16) * (side + 16)) * 16);
    plan.srendBufferBytes = std::max(plan.srendBufferBytes, static_cast<double>(shape.teams) * pixels * 4);
    plan.srendTargetBytes = std::max(plan.srendTargetBytes, static_cast<double>(v.layers) * pixels * 16);
    plan.cpuSecondsPerDump += layerViews * (pixels / rates.pngPixelsPerSecond + rates.pngSecondsPerImage);
  }
  plan.cpuSecondsPerDump += plan.partialPixels * perPixel / rates.decodeCompositeBytesPerSecond;
  // One target and one partial at a time, plus the mapped index of every file.
  plan.finishMemoryBytes = largestTarget + largestPartial + static_cast<double>(shape.ranks) * 48;
  for (int p : shape.finishRanks) plan.secondsPerDump.push_back({p, plan.cpuSecondsPerDump / p});
  return plan;
}

RunShape srendPaperShape() {
  RunShape s;
  s.ranks = 110592;
  s.teams = 216;
  // 27 render calls: two inside-out views of 16 shells and one outside-in of
  // 32 at 4096x2048 RGBA, and 24 monitoring views (hemispheres, octants,
  // slabs) at 2048x1024. The shapes are our reading of the paper's text.
  s.views = {{4096, 2048, 16, 0, 2}, {4096, 2048, 32, 0, 1}, {2048, 1024, 1, 0, 24}};
  s.finishRanks = {1, 16, 216};
  return s;
}

std::string formatPlan(const RunShape& shape, const MeasuredRates& rates, const PlanResult& plan) {
  const auto gib = [](double b) { return b / (1024.0 * 1024 * 1024); };
  std::string s;
  s += fmt::format("run: {} ranks in {} teams, {} views, {} partials\n", shape.ranks, shape.teams, shape.views.size(),
                   toString(shape.precision));
  s += fmt::format("rates on this machine (one core): encode {:.0f} MB/s, decode and composite {:.0f} MB/s in one "
                   "pass (decode alone {:.0f}, composite alone {:.0f}), PNG {:.1f} Mpixel/s + {:.1f} ms per file; "
                   "dump bytes / raw pixel bytes {:.3f} (LZ4)\n",
                   rates.encodeBytesPerSecond / 1e6, rates.decodeCompositeBytesPerSecond / 1e6,
                   rates.decodeBytesPerSecond / 1e6, rates.compositeBytesPerSecond / 1e6,
                   rates.pngPixelsPerSecond / 1e6, 1e3 * rates.pngSecondsPerImage, rates.storedOverRaw);
  s += fmt::format("per dump: {:.2f} Gpixel of partials, {:.1f} GiB in {} files, {} images\n", plan.partialPixels / 1e9,
                   gib(plan.dumpBytes), plan.filesPerDump, plan.images);
  s += fmt::format("finish memory per rank: {:.2f} GiB (one target and one partial at a time); a Srend-style finisher "
                   "holding a buffer per team and every shell: {:.1f} GiB + {:.1f} GiB\n",
                   gib(plan.finishMemoryBytes), gib(plan.srendBufferBytes), gib(plan.srendTargetBytes));
  s += fmt::format("finish work per dump: {:.0f} core-seconds\n", plan.cpuSecondsPerDump);
  for (const auto& [ranks, seconds] : plan.secondsPerDump)
    s += fmt::format("  {:>5} finish ranks: {:8.1f} s per dump\n", ranks, seconds);
  return s;
}

}  // namespace kiln::jobs
