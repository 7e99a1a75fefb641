// SPDX-License-Identifier: Apache-2.0
#include "kiln/render/renderer.h"

#include <algorithm>
#include <map>
#include <mutex>

#include <omp.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "kiln/core/camera_rays.h"
#include "kiln/core/error.h"
#include "kiln/core/huge_pages.h"

namespace kiln::render {

void registerRaycast();  // plugins/raycast/raycast.cpp

namespace {

struct Registry {
  std::mutex mutex;
  std::map<std::string, RendererFactory, std::less<>> factories;
};

Registry& registry() {
  static Registry r;
  return r;
}

}  // namespace

void registerRenderer(std::string name, RendererFactory factory) {
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  r.factories[std::move(name)] = std::move(factory);
}

void registerBuiltinRenderers() {
  static std::once_flag once;
  std::call_once(once, [] { registerRaycast(); });
}

std::unique_ptr<Renderer> createRenderer(std::string_view name) {
  registerBuiltinRenderers();
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  auto it = r.factories.find(name);
  if (it == r.factories.end()) {
    std::vector<std::string> known;
    for (const auto& [key, factory] : r.factories) known.push_back(key);
    throw InvalidArgument(fmt::format("renderer '{}' is unknown; known renderers: {}", name, fmt::join(known, ", ")));
  }
  return it->second();
}

std::vector<std::string> rendererNames() {
  registerBuiltinRenderers();
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  std::vector<std::string> names;
  for (const auto& [key, factory] : r.factories) names.push_back(key);
  return names;
}

namespace {

// A step this much smaller than the brick's cells (a million samples a
// cell) is a mistake, not a render: refused, not marched for hours.
constexpr double kMaxSamplesPerCell = 1 << 20;

void checkStepAgainstCells(const Brick& brick, const View& view) {
  const Box3 box = brick.worldBox();
  double cell = Box3::kInf;  // the smallest mean cell edge
  for (int a = 0; a < 3; ++a) cell = std::min(cell, (box.hi[a] - box.lo[a]) / brick.size[a]);
  if (view.step * kMaxSamplesPerCell < cell)
    throw InvalidArgument(fmt::format("view {} '{}', brick {}: step {} is 1/{:.3g} of the brick's cell edge {}; "
                                      "expected at least 1/{} of it",
                                      view.id, view.name, brick.id, view.step, cell / view.step, cell,
                                      kMaxSamplesPerCell));
}

}  // namespace

std::unique_ptr<PreparedBrick> Renderer::prepare(const Brick& brick, const View& view, int threads) const {
  validate(view);
  validate(brick);
  checkStepAgainstCells(brick, view);
  if (threads < 0) throw InvalidArgument(fmt::format("render of brick {}: threads {}; expected >= 0", brick.id, threads));
  return prepareBrick(brick, view, threads);
}

namespace {

void checkThreads(const Brick& brick, const RenderOptions& options) {
  if (options.threads < 0)
    throw InvalidArgument(fmt::format("render of brick {}: threads {}; expected >= 0", brick.id, options.threads));
}

// A transparent partial of the brick's screen rectangle, for one layer.
PartialPlane blankPartial(const PreparedBrick& prepared, std::uint32_t layer) {
  const Brick& brick = prepared.brick();
  const View& view = prepared.view();
  if (layer >= layerCount(view))
    throw InvalidArgument(fmt::format("render of brick {}: layer {}; view {} '{}' has {} layers", brick.id, layer,
                                      view.id, view.name, layerCount(view)));
  PartialPlane partial;
  partial.viewId = view.id;
  partial.layer = layer;
  partial.brickId = brick.id;
  partial.brickBox = brick.worldBox();
  partial.rect = CameraRays(view).screenRect(intersect(partial.brickBox, view.clipBox));
  const auto pixels = static_cast<std::size_t>(partial.rect.area());
  reserveOnHugePages(partial.pixels, pixels);  // advised before the zeros touch it
  partial.pixels.assign(pixels, PremultipliedRgba{});
  return partial;
}

// A plugin's bad pixel must not poison every later composite, and must not
// pass unseen: it becomes transparent and is counted (true). Rounding may
// leave a channel a few ulps above alpha: that is clamped silently. A NaN or
// infinite channel fails one of the bounds. The pixel is stored only where
// it changes: most are clean, and a partial left unwritten is read from
// memory once, not written back (16 full-frame shell layers are 134 MB at
// 1024x512).
constexpr float kScrubSlack = 1e-5f;
#if defined(__SSE2__)
bool scrubPixel(PremultipliedRgba& p) {
  const __m128 v = _mm_loadu_ps(&p.r), zero = _mm_setzero_ps(), one = _mm_set1_ps(1.0f);
  const __m128 a = _mm_shuffle_ps(v, v, _MM_SHUFFLE(3, 3, 3, 3));
  const __m128 alphaLane = _mm_castsi128_ps(_mm_set_epi32(-1, 0, 0, 0));
  const auto select = [](__m128 mask, __m128 yes, __m128 no) { return _mm_or_ps(_mm_and_ps(mask, yes), _mm_andnot_ps(mask, no)); };
  // Most pixels are already clean (0 <= r, g, b <= a <= 1, no NaN), and the
  // rest of this function would leave them bit for bit as they are.
  if (_mm_movemask_ps(_mm_and_ps(_mm_cmpge_ps(v, zero), _mm_cmple_ps(v, select(alphaLane, one, a)))) == 15) return false;
  const __m128 lower = _mm_set_ps(0.0f, -kScrubSlack, -kScrubSlack, -kScrubSlack);
  const __m128 upper = select(alphaLane, _mm_set1_ps(1.0f + kScrubSlack), _mm_add_ps(a, _mm_set1_ps(kScrubSlack)));
  if (_mm_movemask_ps(_mm_and_ps(_mm_cmpge_ps(v, lower), _mm_cmple_ps(v, upper))) != 15) {
    p = {};
    return true;
  }
  // Operands in std::clamp's order: an equal pair (-0 against 0) keeps the pixel's own value.
  const __m128 clamped = _mm_min_ps(select(alphaLane, one, _mm_min_ps(one, _mm_max_ps(zero, a))), _mm_max_ps(zero, v));
  if (_mm_movemask_ps(_mm_cmpeq_ps(clamped, v)) != 15) _mm_storeu_ps(&p.r, clamped);
  return false;
}
#else
bool scrubPixel(PremultipliedRgba& p) {
  constexpr float s = kScrubSlack;
  const bool valid = (p.a >= 0) & (p.a <= 1 + s) & (p.r >= -s) & (p.g >= -s) & (p.b >= -s) & (p.r <= p.a + s) &
                     (p.g <= p.a + s) & (p.b <= p.a + s);
  if (!valid) {
    p = {};
    return true;
  }
  const float a = std::min(std::max(p.a, 0.0f), 1.0f);
  const PremultipliedRgba clamped{std::min(std::max(p.r, 0.0f), a), std::min(std::max(p.g, 0.0f), a),
                                  std::min(std::max(p.b, 0.0f), a), a};
  if (!(clamped == p)) p = clamped;
  return false;
}
#endif

void scrubPixels(PartialPlane& partial, const RenderOptions& options) {
  const auto count = static_cast<std::ptrdiff_t>(partial.pixels.size());
  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
  std::uint64_t bad = 0;
#pragma omp parallel for num_threads(threads) schedule(static) if (count > 65536) reduction(+ : bad)
  for (std::ptrdiff_t i = 0; i < count; ++i) bad += scrubPixel(partial.pixels[static_cast<std::size_t>(i)]);
  if (options.stats) options.stats->nonFinitePixels += bad;
}

}  // namespace

PartialPlane Renderer::render(const PreparedBrick& prepared, std::uint32_t layer, const RenderOptions& options) const {
  checkThreads(prepared.brick(), options);
  PartialPlane partial = blankPartial(prepared, layer);
  if (!partial.empty()) renderInto(prepared, layer, options, partial);
  scrubPixels(partial, options);
  return partial;
}

std::vector<PartialPlane> Renderer::renderLayers(const Brick& brick, const View& view, const RenderOptions& options) const {
  checkThreads(brick, options);
  const std::unique_ptr<PreparedBrick> prepared = prepare(brick, view, options.threads);
  std::vector<PartialPlane> partials;
  for (std::uint32_t layer = 0; layer < layerCount(view); ++layer) partials.push_back(blankPartial(*prepared, layer));
  if (!partials.front().empty()) renderLayersInto(*prepared, options, partials);
  for (PartialPlane& partial : partials) scrubPixels(partial, options);
  return partials;
}

void Renderer::renderLayersInto(const PreparedBrick& prepared, const RenderOptions& options,
                                std::span<PartialPlane> partials) const {
  for (PartialPlane& partial : partials) renderInto(prepared, partial.layer, options, partial);
}

PartialPlane Renderer::render(const Brick& brick, const View& view, std::uint32_t layer,
                              const RenderOptions& options) const {
  return render(*prepare(brick, view, options.threads), layer, options);
}

}  // namespace kiln::render
