// SPDX-License-Identifier: Apache-2.0
// Finishing one work item: composite each view and layer from its dumps,
// assemble the sphere, finish over the background (or keep alpha), and
// write every image, tile and window. All of an item's files are written to
// temporaries and published together once the last one is complete, so a
// failed item leaves none of its images. Private to kiln_finish.
#pragma once

#include <future>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "kiln/finish/finish_options.h"
#include "kiln/finish/step_check.h"
#include "kiln/finish/work_plan.h"
#include "kiln/formats/image_io.h"

namespace kiln::finish::detail {

struct KeptImage {
  View view;
  std::shared_ptr<const RgbaImage> image;
  std::optional<std::uint32_t> layer;
};

class ItemFinisher {
 public:
  ItemFinisher(const FinishOptions& options, FinishSummary& summary) : o_(options), s_(summary) {}

  // Composites and writes one item. `keep` (may be null) collects the
  // finished images for FinishOptions::onStep. Throws Error naming the
  // dump, view and layer; nothing of the item is then published.
  void run(const WorkItem& item, const OpenStep& step, std::vector<KeptImage>* keep);

 private:
  RgbaImage composite(const WorkItem& item, const View& view, std::uint32_t layer, const OpenStep& step,
                      PixelRect region = {});
  void runInBands(const WorkItem& item, const OpenStep& step);
  // Encodes the image's files (pieces x formats) into temporaries: on
  // another thread while the next image composites, where OpenMP allows
  // more than one thread (one encode in flight: memory stays bounded).
  void write(const View& view, std::shared_ptr<const RgbaImage> image, std::string_view dump,
             std::optional<std::uint32_t> layer);
  void collectEncoded();
  formats::ImageWriteOptions imageOptions() const;
  void commit();

  const FinishOptions& o_;
  FinishSummary& s_;
  // The item's images, complete in their temporaries, published by commit().
  std::vector<std::unique_ptr<formats::ImageRowWriter>> pending_;
  std::future<std::vector<std::unique_ptr<formats::ImageRowWriter>>> encoding_;  // the encode in flight
  int pendingCounted_ = 0;
};

}  // namespace kiln::finish::detail
