// SPDX-License-Identifier: Apache-2.0
#include "kiln/finish/composite.h"

#include <algorithm>
#include <cmath>

#include <omp.h>

#include "kiln/finish/visibility_order.h"

namespace kiln::finish {
namespace {

PixelRect intersection(const PixelRect& a, const PixelRect& b) {
  PixelRect r{std::max(a.x0, b.x0), std::max(a.y0, b.y0), std::min(a.x1, b.x1), std::min(a.y1, b.y1)};
  return r.empty() ? PixelRect{} : r;
}

PixelRect unionOf(const PixelRect& a, const PixelRect& b) {
  if (a.empty()) return b;
  if (b.empty()) return a;
  return {std::min(a.x0, b.x0), std::min(a.y0, b.y0), std::max(a.x1, b.x1), std::max(a.y1, b.y1)};
}

// Threads only pay for large rectangles; a finish rank with many small
// partials uses its cores through MPI or job arrays instead.
constexpr std::int64_t kThreadedArea = 1 << 18;

// `into` (a sub-image: rect + pixels) gets `src` composited behind it.
void accumulateInto(PartialPlane& into, const PartialPlane& src) {
  const PixelRect r = intersection(into.rect, src.rect);
  if (r.empty()) return;
  const std::size_t width = static_cast<std::size_t>(r.width());
#pragma omp parallel for schedule(static) if (r.area() >= kThreadedArea)
  for (int y = r.y0; y < r.y1; ++y) accumulateBehind(&into.at(r.x0, y), &src.at(r.x0, y), width);
}

PartialPlane blankSubImage(PixelRect rect) {
  PartialPlane p;
  p.rect = rect;
  p.pixels.assign(static_cast<std::size_t>(rect.area()), PremultipliedRgba{});
  return p;
}

class TreeCompositor {
 public:
  TreeCompositor(const PartialFeed& feed, const std::vector<std::size_t>& order, int fanIn, PixelRect region,
                 CompositeStats& stats)
      : feed_(feed), order_(order), fanIn_(fanIn), region_(region), stats_(stats) {}

  // Composites order_[begin, end) behind what `into` holds.
  void composite(std::size_t begin, std::size_t end, PartialPlane& into) {
    const std::size_t n = end - begin;
    if (fanIn_ < 2 || n <= static_cast<std::size_t>(fanIn_)) {
      for (std::size_t i = begin; i < end; ++i) leaf(order_[i], into);
      return;
    }
    // A balanced split into fanIn contiguous groups: contiguous, because only
    // neighbours in the visibility order may be composited ahead of the rest.
    for (int g = 0; g < fanIn_; ++g) {
      const std::size_t b = begin + n * static_cast<std::size_t>(g) / static_cast<std::size_t>(fanIn_);
      const std::size_t e = begin + n * static_cast<std::size_t>(g + 1) / static_cast<std::size_t>(fanIn_);
      if (e - b == 1) {
        leaf(order_[b], into);
        continue;
      }
      PixelRect rect;
      for (std::size_t i = b; i < e; ++i) rect = unionOf(rect, feed_.rect(order_[i]));
      rect = intersection(rect, region_);
      if (rect.empty()) continue;
      PartialPlane composer = blankSubImage(rect);
      held_ += composer.pixels.size() * sizeof(PremultipliedRgba);
      stats_.peakBufferBytes = std::max(stats_.peakBufferBytes, held_);
      composite(b, e, composer);
      accumulateInto(into, composer);
      held_ -= composer.pixels.size() * sizeof(PremultipliedRgba);
    }
  }

 private:
  void leaf(std::size_t i, PartialPlane& into) {
    if (intersection(feed_.rect(i), region_).empty()) return;
    feed_.compositeBehind(i, into, scratch_);
    stats_.countRead(feed_, i);
    feed_.release(i);
  }

  const PartialFeed& feed_;
  const std::vector<std::size_t>& order_;
  int fanIn_;
  PixelRect region_;
  CompositeStats& stats_;
  PartialPlane scratch_;
  std::uint64_t held_ = 0;
};

// No global order: every pixel sorts the partials its ray meets. Only the
// partials touching the target's region are held (a band of rows holds its
// own, not the layer's).
void compositePerPixel(const View& view, const PartialFeed& feed, PartialPlane& target, CompositeStats& stats) {
  std::vector<PartialPlane> held;
  std::vector<Box3> boxes;
  for (std::size_t i = 0; i < feed.size(); ++i) {
    if (intersection(feed.rect(i), target.rect).empty()) continue;
    PartialPlane scratch;
    held.push_back(feed.fetch(i, scratch));
    boxes.push_back(feed.box(i));
    stats.countRead(feed, i);
    feed.release(i);
  }
  const std::size_t n = held.size();
  const CameraRays rays(view);
  const PixelRect& r = target.rect;
#pragma omp parallel for schedule(dynamic, 4)
  for (int y = r.y0; y < r.y1; ++y) {
    std::vector<std::size_t> covering;
    for (int x = r.x0; x < r.x1; ++x) {
      covering.clear();
      for (std::size_t i = 0; i < n; ++i) {
        const PixelRect& pr = held[i].rect;
        if (x >= pr.x0 && x < pr.x1 && y >= pr.y0 && y < pr.y1) covering.push_back(i);
      }
      if (covering.empty()) continue;
      std::vector<std::size_t> along = boxesAlongRay(rays.throughPixel(x, y), boxes, covering);
      // A partial whose box the ray misses holds nothing there; keep it, last.
      for (std::size_t i : covering)
        if (std::find(along.begin(), along.end(), i) == along.end()) along.push_back(i);
      PremultipliedRgba& dst = target.at(x, y);
      for (std::size_t i : along) dst = over(dst, held[i].at(x, y));
    }
  }
}

std::size_t bytesPerChannel(PixelPrecision p) {
  switch (p) {
    case PixelPrecision::U8: return 1;
    case PixelPrecision::U16:
    case PixelPrecision::F16: return 2;
    case PixelPrecision::F32: return 4;
  }
  return 4;
}

// A ray whose composite reached the view's early-termination opacity is
// opaque, as the renderer makes a ray that terminates inside one brick: so
// a pixel's alpha is the same for every split of the grid.
void snapTerminated(const View& view, std::vector<PremultipliedRgba>& pixels) {
  const auto threshold = static_cast<float>(view.earlyTermination);
  if (threshold >= 1.0f) return;
  // A select, not a branch: the loop vectorizes.
  for (PremultipliedRgba& p : pixels) p.a = p.a >= threshold ? 1.0f : p.a;
}

// The composited sub-image as an image, its pixels moved (not a second
// image-sized buffer zeroed and thrown away).
RgbaImage imageOf(PartialPlane&& target) {
  RgbaImage image;
  image.width = target.rect.width();
  image.height = target.rect.height();
  image.pixels = std::move(target.pixels);
  return image;
}

}  // namespace

void CompositeStats::countRead(const PartialFeed& feed, std::size_t i) {
  partials++;
  pixelBytes += feed.pixelBytes(i);
  partialPixels += static_cast<std::uint64_t>(feed.rect(i).area());
}

void accumulateBehind(PremultipliedRgba* dst, const PremultipliedRgba* src, std::size_t n) {
  // A plain loop over pixels: GCC vectorizes it (measured faster than
  // hand-flattened float arrays with `omp simd`, see bench_finish).
  for (std::size_t i = 0; i < n; ++i) dst[i] = over(dst[i], src[i]);
}

const PartialPlane& DumpFeed::fetch(std::size_t i, PartialPlane& scratch) const {
  sources_[i].reader->readPartialInto(sources_[i].entry, scratch);
  return scratch;
}

void PartialFeed::compositeBehind(std::size_t i, PartialPlane& into, PartialPlane& scratch) const {
  accumulateInto(into, fetch(i, scratch));
}

void DumpFeed::compositeBehind(std::size_t i, PartialPlane& into, PartialPlane& scratch) const {
  // A partial large enough for threads is decoded whole and composited in
  // parallel rows, where this thread may start a team of its own.
  if (rect(i).area() >= kThreadedArea && omp_get_max_threads() > 1 && !omp_in_parallel())
    return PartialFeed::compositeBehind(i, into, scratch);
  sources_[i].reader->visitPartialTiles(sources_[i].entry, [&](const PixelRect& tile, const PremultipliedRgba* pixels) {
    const PixelRect r = intersection(tile, into.rect);
    if (r.empty()) return;
    const auto width = static_cast<std::size_t>(tile.width());
    for (int y = r.y0; y < r.y1; ++y)
      accumulateBehind(&into.at(r.x0, y),
                       pixels + static_cast<std::size_t>(y - tile.y0) * width + static_cast<std::size_t>(r.x0 - tile.x0),
                       static_cast<std::size_t>(r.width()));
  });
}

void DumpFeed::release(std::size_t i) const { sources_[i].reader->releasePages(sources_[i].entry); }

std::uint64_t DumpFeed::pixelBytes(std::size_t i) const {
  return static_cast<std::uint64_t>(rect(i).area()) * 4 * bytesPerChannel(precision_);
}

RgbaImage compositeView(const View& view, const PartialFeed& feed, const CompositeOptions& options,
                        CompositeStats* stats) {
  CompositeStats local;
  CompositeStats& s = stats ? *stats : local;
  const PixelRect whole{0, 0, view.width, view.height};
  const PixelRect region = options.region.empty() ? whole : intersection(options.region, whole);
  PartialPlane target = blankSubImage(region);

  if (view.effects.maximumIntensity) {
    // Maximum-intensity partials combine by per-channel max: no order needed.
    PartialPlane scratch;
    for (std::size_t i = 0; i < feed.size(); ++i) {
      const PixelRect r = intersection(feed.rect(i), region);
      if (r.empty()) continue;
      const PartialPlane& p = feed.fetch(i, scratch);
      for (int y = r.y0; y < r.y1; ++y)
        for (int x = r.x0; x < r.x1; ++x) {
          PremultipliedRgba& d = target.at(x, y);
          const PremultipliedRgba& q = p.at(x, y);
          d = {std::max(d.r, q.r), std::max(d.g, q.g), std::max(d.b, q.b), std::max(d.a, q.a)};
        }
      s.countRead(feed, i);
      feed.release(i);
    }
    return imageOf(std::move(target));
  }
  std::vector<std::size_t> live;  // partials that touch the region
  for (std::size_t i = 0; i < feed.size(); ++i)
    if (!intersection(feed.rect(i), region).empty()) live.push_back(i);
  std::vector<Box3> boxes;
  std::vector<PixelRect> rects;
  for (std::size_t i : live) boxes.push_back(feed.box(i)), rects.push_back(feed.rect(i));
  if (std::optional<std::vector<std::size_t>> order = tryVisibilityOrder(view, boxes, rects)) {
    for (std::size_t& i : *order) i = live[i];
    TreeCompositor(feed, *order, options.fanIn, region, s).composite(0, order->size(), target);
  } else {
    s.perPixelOrder = true;
    compositePerPixel(view, feed, target, s);
  }
  snapTerminated(view, target.pixels);
  return imageOf(std::move(target));
}

long long finishOverBackground(const View& view, RgbaImage& image) {
  long long replaced = 0;
  for (PremultipliedRgba& p : image.pixels) {
    if (!isFinite(p)) {
      p = view.background;
      ++replaced;
      continue;
    }
    p = over(p, view.background);
  }
  return replaced;
}

long long scrubForAlpha(RgbaImage& image) {
  long long replaced = 0;
  for (PremultipliedRgba& p : image.pixels) {
    if (!isFinite(p)) {
      p = {};
      ++replaced;
      continue;
    }
    p.a = std::clamp(p.a, 0.0f, 1.0f);
    p.r = std::clamp(p.r, 0.0f, p.a), p.g = std::clamp(p.g, 0.0f, p.a), p.b = std::clamp(p.b, 0.0f, p.a);
  }
  return replaced;
}

}  // namespace kiln::finish
