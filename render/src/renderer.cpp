// SPDX-License-Identifier: Apache-2.0
#include "kiln/render/renderer.h"

#include <algorithm>
#include <map>
#include <mutex>

#include <omp.h>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "kiln/core/camera_rays.h"
#include "kiln/core/error.h"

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

std::unique_ptr<PreparedBrick> Renderer::prepare(const Brick& brick, const View& view, int threads) const {
  validate(view);
  validate(brick);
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
  partial.pixels.assign(static_cast<std::size_t>(partial.rect.area()), PremultipliedRgba{});
  return partial;
}

// A plugin's bad pixel must not poison every later composite, and must not
// pass unseen: it becomes transparent and is counted.
void scrubPixels(PartialPlane& partial, const RenderOptions& options) {
  const auto count = static_cast<std::ptrdiff_t>(partial.pixels.size());
  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
  std::uint64_t bad = 0;
#pragma omp parallel for num_threads(threads) schedule(static) if (count > 65536) reduction(+ : bad)
  for (std::ptrdiff_t i = 0; i < count; ++i) {
    PremultipliedRgba& p = partial.pixels[static_cast<std::size_t>(i)];
    // Rounding may leave a channel a few ulps above alpha: clamp that silently.
    constexpr float kSlack = 1e-5f;
    const bool valid = isFinite(p) && p.a >= 0 && p.a <= 1 + kSlack && p.r >= -kSlack && p.g >= -kSlack &&
                       p.b >= -kSlack && p.r <= p.a + kSlack && p.g <= p.a + kSlack && p.b <= p.a + kSlack;
    if (!valid) {
      p = {};
      ++bad;
      continue;
    }
    p.a = std::clamp(p.a, 0.0f, 1.0f);
    p.r = std::clamp(p.r, 0.0f, p.a);
    p.g = std::clamp(p.g, 0.0f, p.a);
    p.b = std::clamp(p.b, 0.0f, p.a);
  }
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
