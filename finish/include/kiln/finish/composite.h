// SPDX-License-Identifier: Apache-2.0
// Compositing partial planes into a target image: front to back, one
// partial at a time (so a finish job holds one target and one partial, not
// a step), flat or through a tree of composers, and finishing the target.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "kiln/core/partial_plane.h"
#include "kiln/core/view.h"
#include "kiln/formats/dump.h"

namespace kiln::finish {

// dst[i] = over(dst[i], src[i]): what is already composited is in front.
void accumulateBehind(PremultipliedRgba* dst, const PremultipliedRgba* src, std::size_t n);

// The partials of one view and layer, known by box and rectangle before any
// pixel is read. fetch() may decode into `scratch` and return it, or return a
// partial it holds; release() says the pixels are no longer needed.
class PartialFeed {
 public:
  virtual ~PartialFeed() = default;
  virtual std::size_t size() const = 0;
  virtual Box3 box(std::size_t i) const = 0;
  virtual PixelRect rect(std::size_t i) const = 0;
  virtual const PartialPlane& fetch(std::size_t i, PartialPlane& scratch) const = 0;
  // Composites partial i behind `into` where they overlap. By default it is
  // fetched whole into `scratch` first; a dump feed decodes it a tile at a
  // time straight into `into`.
  virtual void compositeBehind(std::size_t i, PartialPlane& into, PartialPlane& scratch) const;
  virtual void release(std::size_t) const {}
  // Bytes of pixel input at the stored precision (for throughput figures).
  virtual std::uint64_t pixelBytes(std::size_t i) const { return static_cast<std::uint64_t>(rect(i).area()) * 16; }
};

// Partials already in memory.
class MemoryFeed final : public PartialFeed {
 public:
  explicit MemoryFeed(const std::vector<PartialPlane>& partials) : partials_(partials) {}
  std::size_t size() const override { return partials_.size(); }
  Box3 box(std::size_t i) const override { return partials_[i].brickBox; }
  PixelRect rect(std::size_t i) const override { return partials_[i].rect; }
  const PartialPlane& fetch(std::size_t i, PartialPlane&) const override { return partials_[i]; }

 private:
  const std::vector<PartialPlane>& partials_;
};

// One partial record in an open dump.
struct PartialSource {
  const formats::DumpReader* reader = nullptr;
  formats::IndexEntry entry;
  formats::PartialFootprint footprint;
};

// Partials decoded from their dumps when composited; their pages are dropped after.
class DumpFeed final : public PartialFeed {
 public:
  DumpFeed(std::vector<PartialSource> sources, PixelPrecision precision)
      : sources_(std::move(sources)), precision_(precision) {}
  std::size_t size() const override { return sources_.size(); }
  Box3 box(std::size_t i) const override { return sources_[i].footprint.brickBox; }
  PixelRect rect(std::size_t i) const override { return sources_[i].footprint.rect; }
  const PartialPlane& fetch(std::size_t i, PartialPlane& scratch) const override;
  void compositeBehind(std::size_t i, PartialPlane& into, PartialPlane& scratch) const override;
  void release(std::size_t i) const override;
  std::uint64_t pixelBytes(std::size_t i) const override;

 private:
  std::vector<PartialSource> sources_;
  PixelPrecision precision_;
};

struct CompositeOptions {
  // 0: flat, every partial straight into the target (least memory). k >= 2:
  // Srend's composers and finisher as a balanced tree of fan-in k over the
  // visibility order; each composer holds the union of its inputs'
  // rectangles. Every shape gives the flat result to within float
  // reassociation (docs/VISIBILITY_ORDER.md states the bound).
  int fanIn = 0;
  // Only this part of the image (empty: all of it); the result is region-sized.
  PixelRect region;
};

struct CompositeStats {
  std::uint64_t partials = 0;
  std::uint64_t pixelBytes = 0;        // pixel input at the stored precision
  std::uint64_t partialPixels = 0;     // pixels of the partials read (16 bytes each as floats)
  std::uint64_t peakBufferBytes = 0;   // composer buffers held at once (trees)
  bool perPixelOrder = false;          // no global order existed: ordered per pixel
  // Counts partial i of the feed as read.
  void countRead(const PartialFeed& feed, std::size_t i);
};

// Composites the feed, in visibility order, into a transparent image of the
// region (maximum-intensity views: the per-channel max, in any order). Where
// the bricks admit no global order, each pixel's partials are sorted along
// its own ray (exact; holds all partials in memory). A pixel whose alpha
// reaches the view's early-termination threshold is made opaque, as the
// renderer makes a ray that terminates inside one brick.
RgbaImage compositeView(const View& view, const PartialFeed& feed, const CompositeOptions& options = {},
                        CompositeStats* stats = nullptr);

// Composites `image` over the view's background in place and replaces any
// non-finite pixel by the background. Returns how many pixels were replaced.
long long finishOverBackground(const View& view, RgbaImage& image);

// For images that keep their alpha (shell layers): non-finite or
// out-of-range pixels become transparent / are clamped to premultiplied
// range. Returns how many pixels were replaced.
long long scrubForAlpha(RgbaImage& image);

}  // namespace kiln::finish
