// SPDX-License-Identifier: Apache-2.0
#include "item_finisher.h"

#include <fmt/format.h>

#include <omp.h>

#include <set>

#include "item_outputs.h"
#include "kiln/core/atomic_file.h"
#include "kiln/core/error.h"
#include "kiln/core/output_names.h"
#include "kiln/finish/composite.h"
#include "kiln/finish/sphere.h"
#include "kiln/finish/tiles.h"

namespace kiln::finish::detail {
namespace {

std::string layerText(const WorkItem& item, std::uint32_t layer) {
  return item.layered() ? fmt::format(" layer {}", layer) : "";
}

}  // namespace

formats::ImageWriteOptions ItemFinisher::imageOptions() const {
  formats::ImageWriteOptions options;
  options.pngBits = o_.pngBits;
  options.pngCompression = o_.pngCompression;
  return options;
}

RgbaImage ItemFinisher::composite(const WorkItem& item, const View& view, std::uint32_t layer, const OpenStep& step,
                                  PixelRect region) {
  CompositeOptions options;
  options.fanIn = o_.fanIn;
  options.region = region;
  CompositeStats stats;
  try {
    std::vector<PartialSource> sources;
    std::uint64_t stored = 0;
    for (const auto& reader : step.readers())
      for (const formats::IndexEntry& e : reader->index())
        if (e.type == formats::RecordType::Partial && e.viewId == view.id && e.layer == layer) {
          // The footprint checks the whole record: a damaged partial fails
          // the item here, before the plan could drop it as out of frame.
          sources.push_back({reader.get(), e, reader->footprintOf(e)});
          stored += e.length;
        }
    const DumpFeed feed(std::move(sources), view.precision);
    RgbaImage image = compositeView(view, feed, options, &stats);
    // Bands count the view's partials once, with the first band.
    if (region.empty()) s_.partials += stats.partials;
    else if (region.y0 == 0) s_.partials += feed.size();
    if (region.empty() || region.y0 == 0) s_.storedBytes += stored;
    s_.pixelBytes += stats.pixelBytes;
    s_.partialPixels += stats.partialPixels;
    return image;
  } catch (const Error& e) {
    throw Error(fmt::format("dump {} view {} '{}'{}: {}", item.dump, view.id, view.name, layerText(item, layer), e.what()));
  }
}

void ItemFinisher::run(const WorkItem& item, const OpenStep& step, std::vector<KeptImage>* keep) {
  // What a failed item left: its temporaries go with their writers.
  if (encoding_.valid()) encoding_.wait();
  encoding_ = {};
  pending_.clear();
  pendingCounted_ = 0;
  const bool layered = item.layered();
  // Bands stream rows to files: whoever takes whole images needs them whole.
  if (o_.bandRows > 0 && !item.sphere && !keep && !o_.onImage && !o_.outputFolder.empty()) {
    runInBands(item, step);
    return commit();
  }
  for (std::uint32_t layer : item.layers) {
    std::vector<std::pair<const View*, RgbaImage>> finished;
    for (const View& view : item.views) finished.push_back({&view, composite(item, view, layer, step)});
    if (item.sphere) {
      const View& sphere = item.sphere->sphere;
      finished.push_back({&sphere, assembleSphere(item.views[0], finished[0].second, item.views[1], finished[1].second,
                                                  item.views[2], finished[2].second, sphere.width)});
    }
    const std::optional<std::uint32_t> layerTag = layered ? std::optional(layer) : std::nullopt;
    for (auto& [view, composited] : finished) {
      if (layered && o_.layersKeepAlpha) s_.nonFinitePixels += scrubForAlpha(composited);
      else s_.nonFinitePixels += finishOverBackground(*view, composited);
      // Shared (read only) by the encoder, the callbacks and a kept frame.
      const auto image = std::make_shared<const RgbaImage>(std::move(composited));
      write(*view, image, fmt::format("{:06}", item.dump), layerTag);
      if (o_.writeLatest) write(*view, image, "latest", layerTag);
      if (o_.onImage) o_.onImage(item.dump, {view, image.get(), layerTag});
      if (keep) keep->push_back({*view, image, layerTag});
    }
  }
  commit();
}

// A single view finished o_.bandRows rows at a time: memory is one band and
// one partial; a partial spanning several bands is decoded for each.
void ItemFinisher::runInBands(const WorkItem& item, const OpenStep& step) {
  const View& view = item.views.front();
  const bool layered = item.layered();
  const bool keepAlpha = layered && o_.layersKeepAlpha;
  const formats::ImageWriteOptions writeOptions = imageOptions();
  for (std::uint32_t layer : item.layers) {
    const std::optional<std::uint32_t> tag = layered ? std::optional(layer) : std::nullopt;
    std::vector<formats::ImageRowWriter*> writers;
    std::vector<std::string> dumps{fmt::format("{:06}", item.dump)};
    if (o_.writeLatest) dumps.push_back("latest");
    for (const std::string& dump : dumps)
      for (const std::string& ext : o_.extensions) {
        pending_.push_back(std::make_unique<formats::ImageRowWriter>(
            piecePath(o_, outputStem(view, dump, tag), Piece{}, ext), view.width, view.height,
            keepAlpha || view.background.a < 1, writeOptions));
        writers.push_back(pending_.back().get());
        if (dump != "latest") ++pendingCounted_;
      }
    for (int y0 = 0; y0 < view.height; y0 += o_.bandRows) {
      const PixelRect band{0, y0, view.width, std::min(view.height, y0 + o_.bandRows)};
      RgbaImage rows = composite(item, view, layer, step, band);
      if (keepAlpha) s_.nonFinitePixels += scrubForAlpha(rows);
      else s_.nonFinitePixels += finishOverBackground(view, rows);
      for (formats::ImageRowWriter* w : writers) w->write(rows);
    }
    for (formats::ImageRowWriter* w : writers) w->close();
  }
}

void ItemFinisher::write(const View& view, std::shared_ptr<const RgbaImage> image, std::string_view dump,
                         std::optional<std::uint32_t> layer) {
  if (o_.outputFolder.empty()) return;
  const formats::ImageWriteOptions writeOptions = imageOptions();
  std::vector<std::pair<std::filesystem::path, std::optional<PixelRect>>> files;
  const std::string stem = outputStem(view, dump, layer);
  for (const Piece& piece : piecesOf(o_, view))
    for (const std::string& ext : o_.extensions) {
      files.emplace_back(piecePath(o_, stem, piece, ext), piece.rect);
      if (dump != "latest") ++pendingCounted_;
    }
  auto encode = [image = std::move(image), files = std::move(files), writeOptions] {
    std::vector<std::unique_ptr<formats::ImageRowWriter>> written;
    for (const auto& [path, rect] : files)
      written.push_back(rect ? formats::writeImageUncommitted(path, crop(*image, *rect), writeOptions)
                             : formats::writeImageUncommitted(path, *image, writeOptions));
    return written;
  };
  collectEncoded();  // one encode in flight
  if (omp_get_max_threads() > 1) encoding_ = std::async(std::launch::async, std::move(encode));
  else for (auto& w : encode()) pending_.push_back(std::move(w));
}

void ItemFinisher::collectEncoded() {
  if (!encoding_.valid()) return;
  for (auto& w : encoding_.get()) pending_.push_back(std::move(w));  // rethrows the encoder's error
}

void ItemFinisher::commit() {
  collectEncoded();
  // Every image's data is on disk before any name appears; each folder is
  // synced once, after the item's last rename.
  std::set<std::filesystem::path> folders;
  for (const auto& image : pending_) {
    image->commit(false);
    folders.insert(image->path().has_parent_path() ? image->path().parent_path() : ".");
  }
  for (const std::filesystem::path& folder : folders) syncPath(folder);
  s_.imagesWritten += pendingCounted_;
  pending_.clear();
  pendingCounted_ = 0;
}

}  // namespace kiln::finish::detail
