// SPDX-License-Identifier: Apache-2.0
#include "kiln/explore/exploration.h"

#include <algorithm>
#include <map>

#include <fmt/format.h>

#include "kiln/core/error.h"
#include "kiln/finish/composite.h"
#include "kiln/formats/image_io.h"
#if KILN_HAVE_FFMPEG
#include "kiln/formats/movie.h"
#endif

namespace kiln::explore {
namespace fs = std::filesystem;

BuildSummary buildExploration(const BuildOptions& o) {
  if (o.view.empty())
    throw InvalidArgument(fmt::format("{}: no view given; expected the name of a view with shells (--view NAME)",
                                      o.output.string()));
  finish::FinishOptions f;
  f.dumpRoot = o.dumpRoot;
  f.dumps = o.dumps;
  f.views = {o.view};
  f.assembleSpheres = false;
  f.layersKeepAlpha = true;
  BuildSummary summary;
  std::unique_ptr<formats::ExplorationWriter> writer;
  bool stepOpen = false;
  // Each layer goes into the file as it is finished: one layer image in
  // memory, however many shells or pixels a step has.
  f.onImage = [&](std::uint64_t dump, const finish::FinishedImage& image) {
    const View& view = *image.view;
    if (!writer) {
      formats::ExplorationInfo info;
      info.view = view;
      info.variable = o.variable.empty() ? view.name : o.variable;
      info.precision = o.precision;
      info.order = formats::layerOrderOf(view);
      writer = std::make_unique<formats::ExplorationWriter>(o.output, info, o.append);
    }
    if (!stepOpen) writer->beginStep(dump), stepOpen = true;
    if (image.layer) writer->addLayer(*image.layer, *image.image);
  };
  f.onStepEnd = [&](std::uint64_t dump, bool ok) {
    if (!stepOpen) return;  // failed before any layer, or nothing finished
    stepOpen = false;
    if (!ok) return writer->abandonStep();  // reported by finishSpan
    writer->endStep();
    summary.dumps++;
    if (o.log) o.log(fmt::format("dump {:06}: {} shells added", dump, layerCount(writer->info().view)));
  };
  const finish::FinishSummary finished = finish::finishSpan(f);
  summary.failures = finished.failures;
  // No dump finished: nothing is published (an existing file stays as it was).
  if (!writer || summary.dumps == 0) {
    throw Error(fmt::format("{}: {}: no dump of {} could be finished for view '{}'{}", o.output.string(),
                            fs::exists(o.output) ? "left as it was" : "not written", o.dumpRoot.string(), o.view,
                            finished.failures.empty() ? "" : ": " + finished.failures.front()));
  }
  writer->commit();
  return summary;
}

std::pair<int, int> frontToBackRange(const formats::ExplorationInfo& info, int firstShell, int lastShell) {
  const int n = info.layers();
  if (firstShell < 0 || lastShell >= n || firstShell > lastShell)
    throw InvalidArgument(fmt::format("shells {}:{}; expected 0 <= I <= J < {}", firstShell, lastShell, n));
  if (info.order == formats::LayerOrder::InsideOut) return {firstShell, lastShell};
  return {n - 1 - lastShell, n - 1 - firstShell};
}

namespace {

// Each layer is shrunk as soon as it is read: a server's --max-width bounds
// its memory, not the file's full-size layers.
std::vector<RgbaImage> frontToBackLayers(const formats::ExplorationReader& reader, std::size_t dumpIndex, int factor) {
  std::vector<RgbaImage> layers;
  for (int l = 0; l < reader.info().layers(); ++l) layers.push_back(downscale(reader.readLayer(dumpIndex, l), factor));
  if (reader.info().order == formats::LayerOrder::OutsideIn) std::reverse(layers.begin(), layers.end());
  return layers;
}

}  // namespace

RangeCompositor loadCompositor(const formats::ExplorationReader& reader, std::size_t dumpIndex, int factor) {
  return RangeCompositor(frontToBackLayers(reader, dumpIndex, factor));
}

RgbaImage compositeShellsDirectly(const formats::ExplorationReader& reader, std::size_t dumpIndex, int firstShell,
                                  int lastShell) {
  const auto [first, last] = frontToBackRange(reader.info(), firstShell, lastShell);
  const std::vector<RgbaImage> layers = frontToBackLayers(reader, dumpIndex, 1);
  RgbaImage out(reader.info().width(), reader.info().height());
  for (int i = first; i <= last; ++i)
    finish::accumulateBehind(out.pixels.data(), layers[static_cast<std::size_t>(i)].pixels.data(), out.pixels.size());
  return out;
}

std::vector<std::pair<int, int>> allRanges(int shells) {
  // Every range of 65535 shells would be 2e9 sequences: such a file names its ranges.
  constexpr long long kMostRanges = 1 << 20;
  const long long count = static_cast<long long>(shells) * (shells + 1) / 2;
  if (count > kMostRanges)
    throw InvalidArgument(fmt::format("{} shells make {} ranges; expected at most {} (name the ranges to export)", shells,
                                      count, kMostRanges));
  std::vector<std::pair<int, int>> ranges;
  for (int i = 0; i < shells; ++i)
    for (int j = i; j < shells; ++j) ranges.push_back({i, j});
  return ranges;
}

ExportSummary exportSequences(const formats::ExplorationReader& reader, const ExportOptions& o) {
  const formats::ExplorationInfo& info = reader.info();
  const std::vector<std::pair<int, int>> ranges = o.ranges.empty() ? allRanges(info.layers()) : o.ranges;
  for (const auto& [i, j] : ranges) frontToBackRange(info, i, j);  // every range valid before any work
  std::vector<std::size_t> dumps;
  for (std::size_t d = 0; d < info.dumps.size(); ++d)
    if (o.dumps.contains(info.dumps[d])) dumps.push_back(d);
  if (dumps.empty()) throw InvalidArgument(fmt::format("{}: no dump in the span", reader.path().string()));
  ExportSummary summary;
  summary.ranges = ranges.size();
  const auto name = [&](int i, int j) { return fmt::format("{}.s{:02}-{:02}", info.variable, i, j); };
#if KILN_HAVE_FFMPEG
  std::map<std::pair<int, int>, std::unique_ptr<formats::MovieEncoder>> movies;
  if (!o.movieExtension.empty())
    for (const auto& r : ranges) {
      formats::MovieOptions m;
      m.background = info.view.background;
      m.framesPerSecond = 10;
      movies[r] = std::make_unique<formats::MovieEncoder>(
          o.output / fmt::format("{}.{}", name(r.first, r.second), o.movieExtension), m);
    }
#else
  if (!o.movieExtension.empty()) throw InvalidArgument("explore export: movies need a build with FFmpeg");
#endif
  std::size_t done = 0;
  for (std::size_t d : dumps) {
    const RangeCompositor table = loadCompositor(reader, d);
    for (const auto& [i, j] : ranges) {
      const auto [first, last] = frontToBackRange(info, i, j);
      RgbaImage image = table.composite(first, last);
      finish::finishOverBackground(info.view, image);
      if (o.images) {
        formats::writeImage(o.output / fmt::format("{}.{:06}.png", name(i, j), info.dumps[d]), image);
        summary.images++;
      }
#if KILN_HAVE_FFMPEG
      if (!movies.empty()) movies.at({i, j})->addFrame(image);
#endif
      if (o.progress) o.progress(++done, dumps.size() * ranges.size());
    }
  }
#if KILN_HAVE_FFMPEG
  for (auto& [r, movie] : movies) {
    movie->finish();
    summary.movies++;
  }
#endif
  return summary;
}

}  // namespace kiln::explore
