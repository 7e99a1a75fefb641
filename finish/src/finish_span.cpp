// SPDX-License-Identifier: Apache-2.0
#include "kiln/finish/finish_span.h"

#include <algorithm>
#include <set>
#include <tuple>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "kiln/core/error.h"
#include "kiln/finish/composite.h"
#include "kiln/finish/visibility_order.h"
#include "kiln/formats/image_io.h"

namespace kiln::finish {
namespace fs = std::filesystem;

AssembledStep assembleStep(std::uint64_t dumpNumber, std::vector<DumpFile> files) {
  const std::string step = fmt::format("dump {}", dumpNumber);
  if (files.empty()) throw Error(fmt::format("{}: no dump files", step));

  // Every writer of the step, exactly once.
  const std::uint32_t writers = files.front().contents.header.writerCount;
  std::map<std::uint32_t, const fs::path*> byWriter;
  for (const DumpFile& f : files) {
    const formats::DumpHeader& h = f.contents.header;
    if (h.dumpNumber != dumpNumber)
      throw Error(fmt::format("{}: holds dump {}; expected dump {}", f.path.string(), h.dumpNumber, dumpNumber));
    if (h.writerCount != writers)
      throw Error(fmt::format("{}: says the step has {} writers; {} says {}", f.path.string(), h.writerCount,
                              files.front().path.string(), writers));
    auto [it, fresh] = byWriter.emplace(h.writerIndex, &f.path);
    if (!fresh)
      throw Error(fmt::format("{}: writer {} also wrote {}", f.path.string(), h.writerIndex, it->second->string()));
  }
  if (byWriter.size() != writers) {
    std::vector<std::uint32_t> missing;
    for (std::uint32_t w = 0; w < writers && missing.size() < 20; ++w)
      if (!byWriter.count(w)) missing.push_back(w);
    throw Error(fmt::format("{}: {} of {} writers' files are missing (writers {}{})", step, writers - byWriter.size(),
                            writers, fmt::join(missing, ", "), missing.size() == 20 ? ", ..." : ""));
  }

  AssembledStep assembled;
  assembled.dumpNumber = dumpNumber;
  std::map<std::uint32_t, const fs::path*> viewSource;
  for (DumpFile& f : files) {
    for (const View& v : f.contents.views) {
      auto [it, fresh] = assembled.views.emplace(v.id, v);
      if (fresh) {
        viewSource[v.id] = &f.path;
      } else if (!(it->second == v)) {
        throw Error(fmt::format("{}: view {} differs from the view {} in {}", f.path.string(), v.id, v.id,
                                viewSource[v.id]->string()));
      }
    }
  }
  std::set<std::tuple<std::uint32_t, std::uint32_t, std::uint32_t>> seen;  // view, layer, brick
  for (DumpFile& f : files)
    for (PartialPlane& p : f.contents.partials) {
      if (!seen.insert({p.viewId, p.layer, p.brickId}).second)
        throw Error(fmt::format("{}: brick {} has a second partial for view {} layer {}", f.path.string(), p.brickId,
                                p.viewId, p.layer));
      assembled.partials[p.viewId].push_back(std::move(p));
    }
  return assembled;
}

RgbaImage finishView(const View& view, const std::vector<PartialPlane>& partials, long long* nonFinite) {
  std::vector<Box3> boxes;
  std::vector<PixelRect> rects;
  for (const PartialPlane& p : partials) {
    boxes.push_back(p.brickBox);
    rects.push_back(p.rect);
  }
  std::vector<const PartialPlane*> ordered;
  for (std::size_t i : visibilityOrder(view, boxes, rects)) ordered.push_back(&partials[i]);
  RgbaImage image = compositeFrontToBack(view, ordered);
  const long long replaced = finishOverBackground(view, image);
  if (nonFinite) *nonFinite += replaced;
  return image;
}

std::string imageFileName(const View& view, std::uint64_t dumpNumber, const std::string& extension,
                          std::optional<std::uint32_t> layer) {
  if (layer) return fmt::format("{}.layer{:02}.{:06}.{}", view.name, *layer, dumpNumber, extension);
  return fmt::format("{}.{:06}.{}", view.name, dumpNumber, extension);
}

namespace {

// Reads every file of the step; reports all unreadable files at once.
std::vector<DumpFile> readStep(const fs::path& root, std::uint64_t dumpNumber) {
  std::vector<DumpFile> files;
  std::vector<std::string> errors;
  for (const fs::path& path : formats::listDumpFiles(root, dumpNumber)) {
    try {
      files.push_back({path, formats::readDumpFile(path)});
    } catch (const Error& e) {
      errors.push_back(e.what());
    }
  }
  if (!errors.empty()) throw Error(fmt::format("{}", fmt::join(errors, "\n")));
  if (files.empty())
    throw Error(fmt::format("dump {}: no *.kiln files in {}", dumpNumber,
                            formats::dumpStepFolder(root, dumpNumber).string()));
  return files;
}

}  // namespace

FinishSummary finishSpan(const FinishOptions& options) {
  for (const std::string& ext : options.extensions)
    if (std::find(formats::imageExtensions().begin(), formats::imageExtensions().end(), ext) ==
        formats::imageExtensions().end())
      throw InvalidArgument(fmt::format("image format '{}' is unknown; expected one of {}", ext,
                                        fmt::join(formats::imageExtensions(), ", ")));
  std::vector<std::uint64_t> steps = formats::listDumpSteps(options.dumpRoot);
  std::erase_if(steps, [&](std::uint64_t d) {
    return (options.firstDump && d < *options.firstDump) || (options.lastDump && d > *options.lastDump);
  });

  FinishSummary summary;
  if (steps.empty()) {
    summary.failures.push_back(fmt::format("{}: no dump steps in the span", options.dumpRoot.string()));
    return summary;
  }
  const auto say = [&](const std::string& line) {
    if (options.progress) options.progress(line);
  };
  for (std::size_t s = 0; s < steps.size(); ++s) {
    const std::uint64_t dump = steps[s];
    const std::string counter = fmt::format("[{}/{}] dump {:06}", s + 1, steps.size(), dump);
    try {
      AssembledStep step = assembleStep(dump, readStep(options.dumpRoot, dump));
      // Composite every view before writing any, so a bad view writes nothing of the step.
      // A view whose partials carry layers (shells) is finished once per layer.
      struct Finished {
        const View* view;
        std::optional<std::uint32_t> layer;
        RgbaImage image;
      };
      std::vector<Finished> images;
      for (const auto& [id, view] : step.views) {
        std::map<std::uint32_t, std::vector<PartialPlane>> byLayer;
        for (PartialPlane& p : step.partials[id]) byLayer[p.layer].push_back(std::move(p));
        const bool layered = byLayer.size() > 1 || (byLayer.size() == 1 && byLayer.begin()->first != 0);
        if (byLayer.empty()) byLayer[0];
        for (auto& [layer, partials] : byLayer)
          images.push_back({&view, layered ? std::optional<std::uint32_t>(layer) : std::nullopt,
                            finishView(view, partials, &summary.nonFinitePixels)});
      }
      int written = 0, kept = 0;
      for (const auto& [view, layer, image] : images)
        for (const std::string& ext : options.extensions) {
          if (options.outputFolder.empty()) break;
          const fs::path path = options.outputFolder / imageFileName(*view, dump, ext, layer);
          if (!options.overwrite && fs::exists(path)) {
            ++kept;
            continue;
          }
          formats::writeImage(path, image);
          ++written;
        }
      std::size_t partials = 0;
      for (const auto& [id, list] : step.partials) partials += list.size();
      if (options.onStep) {
        std::vector<FinishedImage> finished;
        for (const auto& [view, layer, image] : images) finished.push_back({view, &image, layer});
        options.onStep(dump, finished);
      }
      summary.stepsFinished++;
      summary.imagesWritten += written;
      summary.imagesKept += kept;
      say(fmt::format("{}: {} views, {} partials -> {} images written, {} kept", counter, step.views.size(), partials,
                      written, kept));
    } catch (const Error& e) {
      summary.failures.push_back(e.what());
      say(fmt::format("{}: FAILED: {}", counter, e.what()));
      if (options.onStep) options.onStep(dump, {});
    }
  }
  return summary;
}

}  // namespace kiln::finish
