// SPDX-License-Identifier: Apache-2.0
#include "kiln/pipelines/movie_job.h"

#include <chrono>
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

}  // namespace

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

RgbaImage MovieAssembler::tile(const std::map<std::string, const RgbaImage*>& images, std::uint64_t dump) {
  const RgbaImage& first = *images.at(views_.front());
  if (views_.size() == 1) return first;
  const int rows = (static_cast<int>(views_.size()) + columns_ - 1) / columns_;
  RgbaImage frame(first.width * columns_, first.height * rows);
  for (std::size_t v = 0; v < views_.size(); ++v) {
    const RgbaImage& img = *images.at(views_[v]);
    if (img.width != first.width || img.height != first.height)
      throw InvalidArgument(fmt::format("{}: dump {}: view {} is {}x{} but view {} is {}x{}; tiles must share a size",
                                        output_.string(), dump, views_[v], img.width, img.height, views_.front(),
                                        first.width, first.height));
    const int ox = static_cast<int>(v) % columns_ * first.width, oy = static_cast<int>(v) / columns_ * first.height;
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x) frame.at(ox + x, oy + y) = img.at(x, y);
  }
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
    summary_.missing.push_back(fmt::format("view {} dump {:06}", view, dump));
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
                            output_.string(), summary_.missing.size(), fmt::join(summary_.missing, ", ")));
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
    if (names.size() != 1)
      throw InvalidArgument(fmt::format("{}: {} views ({}); choose with --view", o.imageFolder.string(),
                                        names.size(), names.empty() ? fmt::format("no images named {}", o.pattern.empty() ? "{view}.{dump}" : o.pattern) : fmt::format("{}", fmt::join(names, ", "))));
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
  const std::uint64_t first = o.firstDump.value_or(*dumps.begin()), last = o.lastDump.value_or(*dumps.rbegin());
  if (first > last) throw InvalidArgument(fmt::format("--span {}:{} is empty", first, last));

  // Checks the container and options before anything else; encodes nothing yet.
  MovieAssembler movie(o.output, views, o.columns, o.missing, o.movie, o.poster, o.progress);
  // Every missing frame is known before anything is encoded.
  if (o.missing == MissingFrames::Error) {
    std::vector<std::string> missing;
    for (std::uint64_t d = first; d <= last; ++d)
      for (const std::string& view : views)
        if (!found[view].count(d)) missing.push_back(fmt::format("view {} dump {:06}", view, d));
    if (!missing.empty())
      throw Error(fmt::format("{}: {} missing frames ({}{}); nothing was written (use --missing skip or hold)",
                              o.output.string(), missing.size(),
                              fmt::join(missing.begin(), missing.begin() + static_cast<long>(std::min<std::size_t>(missing.size(), 20)), ", "),
                              missing.size() > 20 ? ", ..." : ""));
  }

  for (std::uint64_t d = first; d <= last; ++d) {
    std::map<std::string, RgbaImage> loaded;
    std::map<std::string, const RgbaImage*> step;
    for (const std::string& view : views) {
      auto it = found[view].find(d);
      if (it == found[view].end()) continue;
      loaded[view] = formats::readImage(it->second);
      step[view] = &loaded[view];
    }
    movie.addStep(d, step);
    if (d == last) break;  // d + 1 would overflow at the largest dump number
  }
  return movie.finish();
}

}  // namespace kiln::pipelines
