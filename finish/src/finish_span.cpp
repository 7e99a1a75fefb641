// SPDX-License-Identifier: Apache-2.0
#include "kiln/finish/finish_span.h"

#include <algorithm>
#include <chrono>
#include <new>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "item_finisher.h"
#include "item_outputs.h"
#include "kiln/core/error.h"
#include "kiln/core/fault_injection.h"
#include "kiln/formats/image_io.h"

namespace kiln::finish {
namespace fs = std::filesystem;
namespace {

void injectFaults(int rank) {
  if (faultRequested("finish-item", rank)) throw Error(fmt::format("injected fault (KILN_FAULT=finish-item@{})", rank));
  if (faultRequested("finish-alloc", rank)) throw std::bad_alloc();
}

}  // namespace

void checkFinishOptions(const FinishOptions& o) {
  if (o.extensions.empty()) throw InvalidArgument("finish: no image format; expected png, ppm or exr");
  for (const std::string& ext : o.extensions)
    if (std::find(formats::imageExtensions().begin(), formats::imageExtensions().end(), ext) ==
        formats::imageExtensions().end())
      throw InvalidArgument(fmt::format("image format '{}' is unknown; expected one of {}", ext,
                                        fmt::join(formats::imageExtensions(), ", ")));
  if (o.pngBits != 8 && o.pngBits != 16)
    throw InvalidArgument(fmt::format("PNG depth {} bits; expected 8 or 16", o.pngBits));
  if (o.pngCompression < 0 || o.pngCompression > 9)
    throw InvalidArgument(fmt::format("PNG compression {}; expected 0 .. 9", o.pngCompression));
  if (o.tilesRight < 1 || o.tilesDown < 1)
    throw InvalidArgument(fmt::format("tiles {}x{}; expected at least 1x1", o.tilesRight, o.tilesDown));
  if (o.windowDegrees < 0 || o.windowDegrees > 360)
    throw InvalidArgument(fmt::format("window size {} degrees; expected 0 (none) or up to 360", o.windowDegrees));
  if (o.fanIn == 1 || o.fanIn < 0)
    throw InvalidArgument(fmt::format("compositing fan-in {}; expected 0 (flat) or at least 2", o.fanIn));
  if (o.bandRows < 0) throw InvalidArgument(fmt::format("band rows {}; expected 0 (whole images) or more", o.bandRows));
  if (o.bandRows > 0 && (o.tilesRight * o.tilesDown > 1 || o.windowDegrees > 0))
    throw InvalidArgument("finish: bands write whole images only; expected no --tiles or --windows with --band-rows");
  if ((o.onStep || o.onImage || o.onStepEnd) && o.share.count != 1)
    throw InvalidArgument("finish: a movie needs the whole span in one job; expected one share, not several");
}

FinishSummary finishSpan(const FinishOptions& options) {
  checkFinishOptions(options);
  const auto started = std::chrono::steady_clock::now();
  const std::vector<WorkItem> items = planSpan(options);
  FinishSummary summary;
  if (items.empty()) {
    summary.failures.push_back(fmt::format("{}: no dump steps to finish (expected dump.NNNNNN/ folders in it, "
                                           "within the --dumps span where one is given)", options.dumpRoot.string()));
    return summary;
  }
  const std::vector<std::size_t> mine = itemsOfShare(items, options.share);
  summary.items = static_cast<int>(mine.size());
  detail::ItemFinisher finisher(options, summary);
  std::size_t done = 0;
  for (std::size_t k = 0; k < mine.size();) {
    // The items of one dump share its opened files.
    const std::uint64_t dump = items[mine[k]].dump;
    std::size_t end = k;
    while (end < mine.size() && items[mine[end]].dump == dump) ++end;
    std::optional<OpenStep> step;
    bool stepFailed = false;
    std::vector<detail::KeptImage> kept;
    for (; k < end; ++k) {
      const WorkItem& item = items[mine[k]];
      std::string failure;
      // Every failure of one item, whatever its kind, is that item's alone:
      // an MPI rank must reach the job's reduction, never die in between.
      try {
        if (!item.problem.empty()) throw Error(item.problem);
        injectFaults(options.rank);
        const std::vector<fs::path> outputs = detail::outputsOf(options, item, fmt::format("{:06}", dump));
        if (!options.overwrite && !options.onStep && !options.onImage &&
            !options.outputFolder.empty() && detail::upToDate(outputs, item.files)) {
          summary.itemsSkipped++;
          summary.imagesKept += static_cast<int>(outputs.size());
        } else {
          if (!step) step.emplace(dump, item.files);
          finisher.run(item, *step, options.onStep ? &kept : nullptr);
          summary.itemsFinished++;
        }
      } catch (const Error& e) {
        failure = e.what();
      } catch (const std::bad_alloc&) {
        failure = fmt::format("dump {} view '{}': out of memory", dump, item.views.empty() ? "?" : item.views.front().name);
      } catch (const std::exception& e) {
        failure = fmt::format("dump {} view '{}': internal error: {}", dump,
                              item.views.empty() ? "?" : item.views.front().name, e.what());
      }
      if (!failure.empty()) {
        stepFailed = true;
        summary.itemsFailed++;
        summary.failures.push_back(failure);
        if (options.log) options.log(fmt::format("dump {:06}: FAILED: {}", dump, failure));
      }
      ++done;
      if (options.progress) options.progress(done, mine.size(), summary);
    }
    if (!stepFailed) summary.stepsFinished++;
    if (options.onStepEnd) options.onStepEnd(dump, !stepFailed);
    if (options.onStep) {
      std::vector<FinishedImage> images;
      if (!stepFailed)
        for (const detail::KeptImage& i : kept) images.push_back({&i.view, i.image.get(), i.layer});
      options.onStep(dump, images);
    }
  }
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return summary;
}

}  // namespace kiln::finish
