// SPDX-License-Identifier: Apache-2.0
// The renderer interface and its registry. A renderer turns one brick seen
// through one view into a partial plane; plugins are registered by name so a
// view can ask for one (View::renderer).
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "kiln/core/partial_plane.h"
#include "kiln/core/view.h"
#include "kiln/render/brick.h"

namespace kiln::render {

// Everything one render call needs: nothing is kept between calls.
// What a render call did, for benchmarks.
struct RenderStats {
  std::uint64_t samplesTaken = 0;  // classified samples (skipped empty space and terminated rays excluded)
};

struct RenderRequest {
  const Brick& brick;
  const View& view;
  int threads = 0;               // 0: all threads OpenMP offers; a solver may give fewer
  std::uint32_t layer = 0;       // shell layer, < layerCount(view)
  RenderStats* stats = nullptr;  // optional: filled in (added to) by the call
  bool packets = true;           // SIMD ray packets where the CPU has them (false: the scalar loop)
};

class Renderer {
 public:
  virtual ~Renderer() = default;
  virtual std::string_view name() const = 0;

  // Not virtual: validates the request, sizes the partial to the brick's
  // screen rectangle, calls renderInto(), then checks the result (finite,
  // 0 <= a <= 1). Thread-safe: one renderer may serve concurrent calls.
  PartialPlane render(const RenderRequest& request) const;

 protected:
  // Fills partial.pixels (already sized to partial.rect, all transparent).
  virtual void renderInto(const RenderRequest& request, PartialPlane& partial) const = 0;
};

// One partial per shell layer of the view (one for a view without shells).
std::vector<PartialPlane> renderLayers(const Renderer& renderer, const Brick& brick, const View& view, int threads = 0);

using RendererFactory = std::function<std::unique_ptr<Renderer>()>;

// Registration is explicit (static initializers vanish in static links).
void registerRenderer(std::string name, RendererFactory factory);
void registerBuiltinRenderers();
// Throws InvalidArgument listing the known names when `name` is unknown.
std::unique_ptr<Renderer> createRenderer(std::string_view name);
std::vector<std::string> rendererNames();

}  // namespace kiln::render
