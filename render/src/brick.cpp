// SPDX-License-Identifier: Apache-2.0
#include "kiln/render/brick.h"

#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "kiln/core/error.h"

namespace kiln::render {

Vec3 Brick::cellSize() const {
  const double scale = amrFactor > 0 ? 1.0 / amrFactor : static_cast<double>(-amrFactor);
  return {grid.cellSize.x * scale, grid.cellSize.y * scale, grid.cellSize.z * scale};
}

Box3 Brick::worldBox() const {
  // Faces come from integer cell indices, so two bricks sharing a face compute
  // the same double for it and the half-open ownership test splits exactly.
  const double scale = amrFactor > 0 ? 1.0 / amrFactor : static_cast<double>(-amrFactor);
  Box3 box;
  for (int a = 0; a < 3; ++a) {
    box.lo[a] = grid.origin[a] + static_cast<double>(cellOrigin[a]) * scale * grid.cellSize[a];
    box.hi[a] = grid.origin[a] + static_cast<double>(cellOrigin[a] + size[a]) * scale * grid.cellSize[a];
  }
  return box;
}

void validate(const Brick& brick) {
  const auto fail = [&](const std::string& what) {
    throw InvalidArgument(fmt::format("brick {}: {}", brick.id, what));
  };
  for (int a = 0; a < 3; ++a)
    if (brick.size[a] < 1)
      fail(fmt::format("size {}x{}x{}; expected at least one cell per axis", brick.size[0], brick.size[1], brick.size[2]));
  if (brick.ghostWidth < 0) fail(fmt::format("ghost width {}; expected >= 0", brick.ghostWidth));
  if (brick.amrFactor == 0) fail("AMR factor 0; expected a positive (refined) or negative (coarsened) integer");
  for (int a = 0; a < 3; ++a)
    if (!(brick.grid.cellSize[a] > 0) || !std::isfinite(brick.grid.cellSize[a]) || !std::isfinite(brick.grid.origin[a]))
      fail("grid frame must have a finite origin and positive finite cell size");
  std::visit(
      [&](const auto& cells) {
        using T = std::decay_t<decltype(cells)>;
        if (cells.values == nullptr) fail("cell array is null");
        if constexpr (std::is_same_v<T, ScaledByteCells>) {
          if (cells.colorTable == nullptr) fail("1-byte cells need a color table");
        } else if constexpr (std::is_same_v<T, Rgb8Cells>) {
          if (!(cells.opacity >= 0 && cells.opacity <= 1))
            fail(fmt::format("RGB cells have opacity {}; expected 0 <= opacity <= 1", cells.opacity));
        } else if constexpr (std::is_same_v<T, Rgba8Cells>) {
        } else {
          if (cells.transfer == nullptr) fail("float32 cells need a transfer function");
          if (!(cells.valueMax > cells.valueMin) || !std::isfinite(cells.valueMin) || !std::isfinite(cells.valueMax))
            fail(fmt::format("value range [{}, {}]; expected finite min < max", cells.valueMin, cells.valueMax));
        }
      },
      brick.cells);
}

}  // namespace kiln::render
