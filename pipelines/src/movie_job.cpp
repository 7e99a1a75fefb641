// SPDX-License-Identifier: Apache-2.0
#include "kiln/pipelines/movie_job.h"

#include <algorithm>
#include <chrono>
#include <numeric>
#include <set>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "kiln/core/atomic_file.h"
#include "kiln/core/error.h"
#include "kiln/core/output_names.h"
#include "kiln/formats/image_io.h"

namespace kiln::pipelines {
namespace fs = std::filesystem;
namespace {

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// Bilinear sample of a premultiplied image at pixel-centre coordinates.
PremultipliedRgba sampleBilinear(const RgbaImage& img, double x, double y) {
  x = std::clamp(x, 0.0, img.width - 1.0), y = std::clamp(y, 0.0, img.height - 1.0);
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const int x1 = std::min(x0 + 1, img.width - 1), y1 = std::min(y0 + 1, img.height - 1);
  const auto fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
  const auto mix = [](const PremultipliedRgba& a, const PremultipliedRgba& b, float t) {
    return PremultipliedRgba{a.r + (b.r - a.r) * t, a.g + (b.g - a.g) * t, a.b + (b.b - a.b) * t, a.a + (b.a - a.a) * t};
  };
  return mix(mix(img.at(x0, y0), img.at(x1, y0), fx), mix(img.at(x0, y1), img.at(x1, y1), fx), fy);
}

// Draws `img` into the cell at (ox, oy) of size w x h: as it is when it has
// the cell's size, else scaled to fit (aspect kept, centred, transparent around).
void fitInto(RgbaImage& frame, const RgbaImage& img, int ox, int oy, int w, int h) {
  if (img.width == w && img.height == h) {
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) frame.at(ox + x, oy + y) = img.at(x, y);
    return;
  }
  const double scale = std::min(static_cast<double>(w) / img.width, static_cast<double>(h) / img.height);
  const int fw = std::max(1, static_cast<int>(std::lround(img.width * scale)));
  const int fh = std::max(1, static_cast<int>(std::lround(img.height * scale)));
  const int x0 = ox + (w - fw) / 2, y0 = oy + (h - fh) / 2;
  for (int y = 0; y < fh; ++y)
    for (int x = 0; x < fw; ++x)
      frame.at(x0 + x, y0 + y) = sampleBilinear(img, (x + 0.5) / scale - 0.5, (y + 0.5) / scale - 0.5);
}

}  // namespace

std::string describeMissing(const std::vector<MissingFrame>& missing, std::size_t shown) {
  std::map<std::string, std::vector<std::uint64_t>> byView;
  std::vector<std::string> order;
  for (const MissingFrame& m : missing) {
    if (!byView.count(m.view)) order.push_back(m.view);
    byView[m.view].push_back(m.dump);
  }
  std::vector<std::string> parts;
  for (const std::string& view : order) {
    const std::vector<std::uint64_t>& dumps = byView[view];
    std::vector<std::string> numbers;
    for (std::size_t i = 0; i < std::min(dumps.size(), shown); ++i) numbers.push_back(fmt::format("{:06}", dumps[i]));
    std::string list = fmt::format("{}", fmt::join(numbers, ", "));
    if (dumps.size() > shown) list += fmt::format(" and {} more", dumps.size() - shown);
    parts.push_back(fmt::format("view {}: dump{} {}", view, dumps.size() == 1 ? "" : "s", list));
  }
  return fmt::format("{}", fmt::join(parts, "; "));
}

std::uint64_t dumpCadence(const std::vector<std::uint64_t>& sortedDumps) {
  std::uint64_t g = 0;
  for (std::size_t i = 1; i < sortedDumps.size(); ++i) g = std::gcd(g, sortedDumps[i] - sortedDumps[i - 1]);
  return g == 0 ? 1 : g;
}

MissingFrames parseMissingFrames(const std::string& text) {
  if (text == "error") return MissingFrames::Error;
  if (text == "skip") return MissingFrames::Skip;
  if (text == "hold") return MissingFrames::Hold;
  throw InvalidArgument(fmt::format("--missing '{}': expected error, skip or hold", text));
}

MovieAssembler::MovieAssembler(fs::path output, std::vector<std::string> views, int columns, MissingFrames policy,
                               formats::MovieOptions options, fs::path poster,
                               std::function<void(const std::string&)> progress)
    : output_(std::move(output)),
      poster_(std::move(poster)),
      views_(std::move(views)),
      columns_(columns > 0 ? columns : static_cast<int>(views_.size())),
      policy_(policy),
      options_(std::move(options)),
      progress_(std::move(progress)) {
  if (views_.empty()) throw InvalidArgument(fmt::format("{}: no view to make a movie of", output_.string()));
  encoder_ = std::make_unique<formats::MovieEncoder>(output_, options_);
  startSeconds_ = now();
}

MovieAssembler::~MovieAssembler() = default;

RgbaImage MovieAssembler::tile(const std::map<std::string, const RgbaImage*>& images, std::uint64_t /*dump*/) {
  const RgbaImage& first = *images.at(views_.front());
  if (views_.size() == 1) return first;
  // Every cell has the largest view's size; smaller views are fitted into theirs.
  int w = 0, h = 0;
  for (const std::string& view : views_) {
    w = std::max(w, images.at(view)->width);
    h = std::max(h, images.at(view)->height);
  }
  const int rows = (static_cast<int>(views_.size()) + columns_ - 1) / columns_;
  RgbaImage frame(w * columns_, h * rows);
  for (std::size_t v = 0; v < views_.size(); ++v)
    fitInto(frame, *images.at(views_[v]), static_cast<int>(v) % columns_ * w, static_cast<int>(v) / columns_ * h, w, h);
  return frame;
}

void MovieAssembler::addStep(std::uint64_t dump, const std::map<std::string, const RgbaImage*>& images) {
  std::map<std::string, const RgbaImage*> use;
  bool held = false, complete = true;
  for (const std::string& view : views_) {
    auto it = images.find(view);
    if (it != images.end() && it->second) {
      use[view] = it->second;
      continue;
    }
    summary_.missing.push_back({view, dump});
    auto last = last_.find(view);
    if (policy_ == MissingFrames::Hold && last != last_.end()) {
      use[view] = &last->second;
      held = true;
    } else {
      complete = false;
    }
  }
  if (!complete) {
    summary_.skipped.push_back(dump);
    return;
  }
  const RgbaImage frame = tile(use, dump);
  encoder_->addFrame(frame);
  ++summary_.frames;
  summary_.held += held;
  if (policy_ == MissingFrames::Hold)
    for (const auto& [view, img] : use)
      if (img != &last_[view]) last_[view] = *img;
  if (!poster_.empty() && !posterWritten_) {
    RgbaImage poster = frame;
    for (PremultipliedRgba& p : poster.pixels) p = over(p, options_.background);
    formats::writeImage(poster_, poster);
    posterWritten_ = true;
  }
  if (progress_ && summary_.frames % 25 == 0)
    progress_(fmt::format("movie: {} frames (dump {:06}), {:.1f} frames/s", summary_.frames, dump,
                          summary_.frames / std::max(now() - startSeconds_, 1e-9)));
}

MovieSummary MovieAssembler::finish() {
  if (policy_ == MissingFrames::Error && !summary_.missing.empty())
    throw Error(fmt::format("{}: {} missing frames ({}); nothing was written (use --missing skip or hold)",
                            output_.string(), summary_.missing.size(), describeMissing(summary_.missing)));
  if (summary_.frames == 0) throw Error(fmt::format("{}: no frames to encode; nothing was written", output_.string()));
  encoder_->finish();
  summary_.seconds = now() - startSeconds_;
  summary_.width = encoder_->width();
  summary_.height = encoder_->height();
  summary_.codec = encoder_->codecName();
  summary_.bytes = fs::file_size(output_);
  summary_.durationSeconds = static_cast<double>(summary_.frames) / options_.framesPerSecond;
  return summary_;
}

MovieSummary makeMovieFromFolder(const MovieFolderOptions& o) {
  std::error_code ec;
  if (!fs::is_directory(o.imageFolder, ec))
    throw IoError(fmt::format("{}: not an image folder", o.imageFolder.string()));
  // Names read back by the rules finish wrote them by (subfolders included).
  const OutputNamePattern naming(o.pattern, false);
  std::map<std::string, std::map<std::uint64_t, fs::path>> found;
  for (const auto& entry : fs::recursive_directory_iterator(o.imageFolder)) {
    const fs::path& path = entry.path();
    const std::string ext = path.extension().string();
    if (!entry.is_regular_file() || (ext != ".png" && ext != ".exr" && ext != ".ppm") || isAtomicTemporary(path)) continue;
    fs::path stem = fs::relative(path, o.imageFolder);
    stem.replace_extension();
    if (const auto parsed = naming.parse(stem.generic_string())) found[parsed->view].emplace(parsed->dump, path);
  }
  std::vector<std::string> views = o.views;
  std::vector<std::string> names;
  for (const auto& [view, frames] : found) names.push_back(view);
  if (views.empty()) {
    if (names.empty())
      throw InvalidArgument(fmt::format("{}: no finished images in it (expected .png, .ppm or .exr files named {}, "
                                        "as kiln finish writes them)", o.imageFolder.string(),
                                        o.pattern.empty() ? "{view}.{dump}" : o.pattern));
    if (names.size() != 1)
      throw InvalidArgument(fmt::format("{}: images of {} views ({}); choose one with --view", o.imageFolder.string(),
                                        names.size(), fmt::join(names, ", ")));
    views = names;
  }
  std::set<std::uint64_t> dumps;
  for (const std::string& view : views) {
    auto it = found.find(view);
    if (it == found.end())
      throw InvalidArgument(fmt::format("{}: no images of view '{}' (found: {})", o.imageFolder.string(), view,
                                        fmt::join(names, ", ")));
    for (const auto& [dump, path] : it->second) dumps.insert(dump);
  }
  // The frames: the solver's cadence through the span, from its first dump.
  std::vector<std::uint64_t> present;
  for (std::uint64_t d : dumps)
    if ((!o.firstDump || d >= *o.firstDump) && (!o.lastDump || d <= *o.lastDump)) present.push_back(d);
  if (present.empty())
    throw InvalidArgument(fmt::format("{}: no images in --span {}:{}", o.imageFolder.string(),
                                      o.firstDump ? fmt::format("{}", *o.firstDump) : "",
                                      o.lastDump ? fmt::format("{}", *o.lastDump) : ""));
  const std::uint64_t every = o.every > 0 ? o.every : dumpCadence(present);
  const std::uint64_t first = o.firstDump.value_or(present.front()), last = o.lastDump.value_or(present.back());
  std::vector<std::uint64_t> frames;
  for (std::uint64_t d = first; d <= last; d += every) {
    frames.push_back(d);
    if (last - d < every) break;  // d + every would pass the last (or overflow)
  }

  // Checks the container and options before anything else; encodes nothing yet.
  MovieAssembler movie(o.output, views, o.columns, o.missing, o.movie, o.poster, o.progress);
  // The missing frames are known, and reported once, before anything is encoded.
  if (o.missing == MissingFrames::Error) {
    std::vector<MissingFrame> missing;
    for (std::uint64_t d : frames)
      for (const std::string& view : views)
        if (!found[view].count(d)) missing.push_back({view, d});
    if (!missing.empty())
      throw Error(fmt::format("{}: {} of {} frames (every {} dumps from {:06} to {:06}) are missing ({}); nothing was "
                              "written (use --missing skip or hold, or --every N)",
                              o.output.string(), missing.size(), frames.size() * views.size(), every, first, last,
                              describeMissing(missing)));
  }

  for (std::uint64_t d : frames) {
    std::map<std::string, RgbaImage> loaded;
    std::map<std::string, const RgbaImage*> step;
    for (const std::string& view : views) {
      auto it = found[view].find(d);
      if (it == found[view].end()) continue;
      loaded[view] = formats::readImage(it->second);
      step[view] = &loaded[view];
    }
    movie.addStep(d, step);
  }
  MovieSummary summary = movie.finish();
  summary.cadence = every;
  return summary;
}

}  // namespace kiln::pipelines
