// SPDX-License-Identifier: Apache-2.0
#include "movie_flags.h"

#include <cstdint>
#include <cstdio>
#include <optional>
#include <string_view>
#include <tuple>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cli_support.h"
#include "kiln/core/error.h"
#include "kiln/core/whole_numbers.h"

namespace kiln::cli {

void addMovieFlags(CLI::App* cmd, MovieFlags& f) {
  cmd->add_option("--view", f.views, "View(s) to show, comma-separated; several tile into one frame");
  cmd->add_option("--columns", f.columns, "Tiles per row when several views are shown (default: all in one row)");
  cmd->add_option("--fps", f.fps, "Frames per second")->capture_default_str();
  cmd->add_option("--crf", f.crf, "Constant quality (lower is better); default: the codec's");
  cmd->add_option("--bitrate", f.bitRate, "Target bit rate instead of --crf, e.g. 5M or 800k");
  cmd->add_option("--preset", f.preset, "Speed: ultrafast .. veryslow")->capture_default_str();
  cmd->add_option("--fit", f.fit, "Scale to fit within WxH (keeps the aspect, even sizes)");
  cmd->add_option("--chroma", f.chroma, "420, 444 or rgb (4:2:0 smears thin colormap lines)")->capture_default_str();
  cmd->add_flag("--lossless", f.lossless, "FFV1 in .mkv, bit-exact RGB");
  cmd->add_option("--codec", f.codec, "libvpx-vp9, libx264, libx265, libsvtav1, libaom-av1, ffv1 (default by container)");
  cmd->add_option("--background", f.background, "Opaque background R,G,B in 0..1")->capture_default_str();
  cmd->add_option("--poster", f.poster, "Also write the first frame as this PNG");
  cmd->add_option("--missing", f.missing, "A missing frame: error, skip or hold (repeat the previous)")->capture_default_str();
  cmd->add_option("--threads", f.threads, "Encoder threads (0: automatic)")->capture_default_str();
}

namespace {

// "5M", "800k" or "2500000": bits per second, at most a terabit (an encoder
// takes an int64; anything near it is a typo).
std::int64_t parseBitRate(const std::string& text) {
  const char unit = text.back();
  const double scale = unit == 'k' || unit == 'K' ? 1e3 : unit == 'M' || unit == 'm' ? 1e6 : 1;
  const std::optional<double> value =
      wholeFiniteNumber(std::string_view(text).substr(0, text.size() - (scale > 1 ? 1 : 0)));
  if (!value || !(*value > 0) || !(*value * scale <= 1e12))
    throw InvalidArgument(fmt::format("--bitrate '{}': expected a rate > 0 with an optional k or M, e.g. 5M or 800k", text));
  return static_cast<std::int64_t>(*value * scale);
}

}  // namespace

formats::MovieOptions movieOptions(const MovieFlags& f) {
  formats::MovieOptions o;
  o.codec = f.codec;
  o.framesPerSecond = f.fps;
  o.crf = f.crf;
  o.preset = f.preset;
  o.lossless = f.lossless;
  o.threads = f.threads;
  if (f.chroma == "420") o.chroma = formats::ChromaFormat::Yuv420;
  else if (f.chroma == "444") o.chroma = formats::ChromaFormat::Yuv444;
  else if (f.chroma == "rgb") o.chroma = formats::ChromaFormat::Rgb;
  else throw InvalidArgument(fmt::format("--chroma '{}': expected 420, 444 or rgb", f.chroma));
  if (!f.fit.empty()) std::tie(o.fitWidth, o.fitHeight) = parseSize(f.fit, "--fit", 2);
  if (f.columns < 0) throw InvalidArgument(fmt::format("--columns {}: expected 1 or more (0: all in one row)", f.columns));
  if (!f.bitRate.empty()) o.bitRate = parseBitRate(f.bitRate);
  const std::array<double, 3> rgb = parseTriple(f.background, "--background", "R,G,B", 0, 1);
  o.background = {static_cast<float>(rgb[0]), static_cast<float>(rgb[1]), static_cast<float>(rgb[2]), 1.0f};
  return o;
}

void printMovieSummary(const pipelines::MovieSummary& s, const std::string& path) {
  fmt::print("movie {}: {} frames, {}x{} {}, {:.2f} s at {:.0f} fps, {} bytes ({:.0f} kbit/s); encoded at {:.1f} frames/s\n",
             path, s.frames, s.width, s.height, s.codec, s.durationSeconds,
             s.durationSeconds > 0 ? s.frames / s.durationSeconds : 0.0, s.bytes,
             s.durationSeconds > 0 ? static_cast<double>(s.bytes) * 8e-3 / s.durationSeconds : 0.0,
             s.frames / std::max(s.seconds, 1e-9));
  if (s.cadence > 1) fmt::print("  a frame every {} dump numbers (the dumps' cadence)\n", s.cadence);
  // Each missing frame once: held (repeats the previous) or left out.
  if (!s.missing.empty())
    fmt::print("  {} missing frames, {}: {}\n", s.missing.size(),
               s.held > 0 ? fmt::format("{} held", s.held) : fmt::format("{} dump steps left out", s.skipped.size()),
               pipelines::describeMissing(s.missing));
}
}  // namespace kiln::cli
