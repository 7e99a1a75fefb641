// SPDX-License-Identifier: Apache-2.0
// The renderer interface and its registry. A renderer turns one brick seen
// through one view into a partial plane per layer; plugins are registered
// by name so a view can ask for one (View::renderer).
//
// A render call is two steps: prepare() builds what every layer of a view
// shares for one brick (classification tables, empty-space blocks), then
// render() marches one layer. renderLayers() does both for a whole view,
// marching each ray across all its layers in one pass where the plugin can.
// Nothing is kept between calls of different views or bricks.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "kiln/core/partial_plane.h"
#include "kiln/core/view.h"
#include "kiln/render/brick.h"

namespace kiln::render {

// What render calls did (added to by each call), for benchmarks and reports.
struct RenderStats {
  std::uint64_t samplesTaken = 0;     // classified samples (skipped empty space and terminated rays excluded)
  std::uint64_t nonFinitePixels = 0;  // pixels a plugin produced non-finite or outside premultiplied range; made transparent
  std::string kernel;                 // the inner loop that ran, e.g. "packets AVX3 x16" or "scalar"
  // Error budget: blocks of cells where even the lattice step is estimated
  // over the budget (they take every sample; the budget may not be met there).
  std::uint64_t blocksOverBudget = 0;
};

struct RenderOptions {
  int threads = 0;               // 0: all threads OpenMP offers; a solver may give fewer
  RenderStats* stats = nullptr;  // optional
};

// What a renderer keeps of one brick for one view while it renders the
// view's layers. Holds copies of the brick (a view of the caller's cells,
// which must outlive it) and of the view.
class PreparedBrick {
 public:
  PreparedBrick(const Brick& brick, const View& view) : brick_(brick), view_(view) {}
  virtual ~PreparedBrick() = default;
  const Brick& brick() const { return brick_; }
  const View& view() const { return view_; }

 private:
  Brick brick_;
  View view_;
};

class Renderer {
 public:
  virtual ~Renderer() = default;
  virtual std::string_view name() const = 0;

  // Validates the brick and view (InvalidArgument naming them), then builds
  // what every layer shares. `threads` as in RenderOptions.
  std::unique_ptr<PreparedBrick> prepare(const Brick& brick, const View& view, int threads = 0) const;

  // One layer of a prepared brick, sized to the brick's screen rectangle.
  // Not virtual: checks the plugin's pixels (finite, premultiplied, 0 <= a
  // <= 1); a pixel that is not is made transparent and counted in
  // RenderStats::nonFinitePixels. Thread-safe.
  PartialPlane render(const PreparedBrick& prepared, std::uint32_t layer, const RenderOptions& options = {}) const;

  // Every layer of the view, the brick prepared once.
  std::vector<PartialPlane> renderLayers(const Brick& brick, const View& view, const RenderOptions& options = {}) const;
  // prepare() and one layer.
  PartialPlane render(const Brick& brick, const View& view, std::uint32_t layer = 0,
                      const RenderOptions& options = {}) const;

 protected:
  virtual std::unique_ptr<PreparedBrick> prepareBrick(const Brick& brick, const View& view, int threads) const = 0;
  // Fills partial.pixels (already sized to partial.rect, all transparent).
  virtual void renderInto(const PreparedBrick& prepared, std::uint32_t layer, const RenderOptions& options,
                          PartialPlane& partial) const = 0;
  // Every layer at once (partials[i].layer, all of the same rectangle): a
  // plugin that can march each ray once across the shells overrides this;
  // the default renders them one by one.
  virtual void renderLayersInto(const PreparedBrick& prepared, const RenderOptions& options,
                                std::span<PartialPlane> partials) const;
};

using RendererFactory = std::function<std::unique_ptr<Renderer>()>;

// Registration is explicit (static initializers vanish in static links).
void registerRenderer(std::string name, RendererFactory factory);
void registerBuiltinRenderers();
// Throws InvalidArgument listing the known names when `name` is unknown.
std::unique_ptr<Renderer> createRenderer(std::string_view name);
std::vector<std::string> rendererNames();

}  // namespace kiln::render
