// SPDX-License-Identifier: Apache-2.0
#include "kiln/render/renderer.h"

#include <map>
#include <mutex>

#include <omp.h>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "kiln/core/error.h"
#include "kiln/core/camera_rays.h"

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

PartialPlane Renderer::render(const RenderRequest& request) const {
  validate(request.view);
  validate(request.brick);
  if (request.threads < 0)
    throw InvalidArgument(fmt::format("render of brick {}: threads {}; expected >= 0", request.brick.id, request.threads));

  if (request.layer >= layerCount(request.view))
    throw InvalidArgument(fmt::format("render of brick {}: layer {}; view {} '{}' has {} layers", request.brick.id,
                                      request.layer, request.view.id, request.view.name, layerCount(request.view)));
  PartialPlane partial;
  partial.viewId = request.view.id;
  partial.layer = request.layer;
  partial.brickId = request.brick.id;
  partial.brickBox = request.brick.worldBox();
  const Box3 sampled = intersect(partial.brickBox, request.view.clipBox);
  partial.rect = CameraRays(request.view).screenRect(sampled);
  partial.pixels.assign(static_cast<std::size_t>(partial.rect.area()), PremultipliedRgba{});
  if (!partial.empty()) renderInto(request, partial);

  // A plugin bug must not poison every later composite: clamp what it made.
  const auto count = static_cast<std::ptrdiff_t>(partial.pixels.size());
  const int threads = request.threads > 0 ? request.threads : omp_get_max_threads();
#pragma omp parallel for num_threads(threads) schedule(static) if (count > 65536)
  for (std::ptrdiff_t i = 0; i < count; ++i) {
    PremultipliedRgba& p = partial.pixels[static_cast<std::size_t>(i)];
    if (!isFinite(p)) {
      p = {};
      continue;
    }
    p.a = std::clamp(p.a, 0.0f, 1.0f);
    p.r = std::clamp(p.r, 0.0f, p.a);
    p.g = std::clamp(p.g, 0.0f, p.a);
    p.b = std::clamp(p.b, 0.0f, p.a);
  }
  return partial;
}

std::vector<PartialPlane> renderLayers(const Renderer& renderer, const Brick& brick, const View& view, int threads) {
  std::vector<PartialPlane> partials;
  for (std::uint32_t layer = 0; layer < layerCount(view); ++layer) partials.push_back(renderer.render({brick, view, threads, layer}));
  return partials;
}

}  // namespace kiln::render
