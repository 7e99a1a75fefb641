// SPDX-License-Identifier: Apache-2.0
#include "kiln/render/brick.h"

#include <algorithm>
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
  // Faces come from integer cell indices (or the shared coordinate values),
  // so two bricks sharing a face compute the same double for it and the
  // half-open ownership test splits exactly.
  const double scale = amrFactor > 0 ? 1.0 / amrFactor : static_cast<double>(-amrFactor);
  Box3 box;
  for (int a = 0; a < 3; ++a) {
    // The owned span in this brick's own cells (nodes): [first, last).
    std::int64_t first = cellOrigin[a], last = cellOrigin[a] + size[a];
    if (centering == Centering::Node && domainCells[a] > 0) last = std::min(last, domainCells[a] - 1);
    if (const double* c = coordinates[a]) {
      // Array index of the owned span's ends: ghosts come first.
      box.lo[a] = c[ghostWidth];
      box.hi[a] = c[ghostWidth + (last - first)];
    } else {
      box.lo[a] = grid.origin[a] + static_cast<double>(first) * scale * grid.cellSize[a];
      box.hi[a] = grid.origin[a] + static_cast<double>(last) * scale * grid.cellSize[a];
    }
  }
  return box;
}

void validate(const Brick& brick) {
  const auto fail = [&](const std::string& what) {
    throw InvalidArgument(fmt::format("brick {}: {}", brick.id, what));
  };
  for (int a = 0; a < 3; ++a)
    if (brick.size[a] < 1 || brick.size[a] > kMaxBrickSide)
      fail(fmt::format("size {}x{}x{}; expected at least one cell and at most 2^30 per axis", brick.size[0],
                       brick.size[1], brick.size[2]));
  if (brick.ghostWidth < 0 || brick.ghostWidth > kMaxGhostWidth)
    fail(fmt::format("ghost width {}; expected 0..{}", brick.ghostWidth, kMaxGhostWidth));
  const std::array<std::int64_t, 3> allocated = brick.allocatedSize();
  if (static_cast<double>(allocated[0]) * static_cast<double>(allocated[1]) * static_cast<double>(allocated[2]) > kMaxBrickCells)
    fail(fmt::format("array of {}x{}x{} cells (ghosts included); expected at most 2^48 cells", allocated[0],
                     allocated[1], allocated[2]));
  for (int a = 0; a < 3; ++a) {
    const std::int64_t origin = brick.cellOrigin[a], domain = brick.domainCells[a];
    if (origin < -(std::int64_t{1} << 50) || origin > (std::int64_t{1} << 50))
      fail(fmt::format("cell origin {} along axis {}; expected |origin| <= 2^50", origin, a));
    // The domain is counted in level-0 cells, the origin in the brick's own.
    if (domain > 0 && brick.amrFactor == 1 && (origin < 0 || origin + brick.size[a] > domain))
      fail(fmt::format("cells {}..{} along axis {} lie outside the domain's 0..{}; expected 0 <= cell origin and "
                       "cell origin + size <= domain size",
                       origin, origin + brick.size[a] - 1, a, domain - 1));
  }
  if (brick.amrFactor == 0) fail("AMR factor 0; expected a positive (refined) or negative (coarsened) integer");
  for (int a = 0; a < 3; ++a)
    if (!(brick.grid.cellSize[a] > 0) || !std::isfinite(brick.grid.cellSize[a]) || !std::isfinite(brick.grid.origin[a]))
      fail("grid frame must have a finite origin and positive finite cell size");
  if (brick.centering == Centering::Node && brick.amrFactor != 1)
    fail(fmt::format("node-centred with AMR factor {}; expected 1", brick.amrFactor));
  for (int a = 0; a < 3; ++a) {
    // A node-centred box ends at the next brick's first node (which the
    // array must hold, as a ghost), or at the domain's last node.
    if (brick.centering == Centering::Node && brick.domainCells[a] <= 0)
      fail(fmt::format("node-centred with domain size {} along axis {}; expected the grid's node count", brick.domainCells[a], a));
    if (brick.centering == Centering::Node && brick.ghostWidth == 0 && brick.cellOrigin[a] + brick.size[a] < brick.domainCells[a])
      fail(fmt::format("node-centred without ghosts, and along axis {} nodes {}..{} stop before the domain's last ({}); "
                       "expected a ghost layer holding the next brick's first node, or kiln's ghost exchange",
                       a, brick.cellOrigin[a], brick.cellOrigin[a] + brick.size[a] - 1, brick.domainCells[a] - 1));
    if (brick.domainCells[a] < 0) fail(fmt::format("domain size {} along axis {}; expected >= 0 (0: unknown)", brick.domainCells[a], a));
    const double* c = brick.coordinates[a];
    if (!c) continue;
    if (brick.amrFactor != 1) fail(fmt::format("stretched axis {} with AMR factor {}; expected 1", a, brick.amrFactor));
    const std::int64_t n = brick.allocatedSize()[a] + (brick.centering == Centering::Cell ? 1 : 0);
    for (std::int64_t i = 0; i < n; ++i)
      if (!std::isfinite(c[i]) || (i > 0 && !(c[i] > c[i - 1])))
        fail(fmt::format("axis {} coordinate {} is {}; expected {} finite ascending {} positions (ghosts included)", a, i,
                         c[i], n, brick.centering == Centering::Cell ? "cell-face" : "node"));
  }
  std::visit(
      [&](const auto& cells) {
        using T = std::decay_t<decltype(cells)>;
        if (cells.values == nullptr) fail("cell array is null");
        if constexpr (std::is_same_v<T, ScaledByteCells>) {
          if (cells.colorTable == nullptr) fail("1-byte cells need a color table");
          // Straight colours and opacities are fractions (see TransferFunction).
          for (std::size_t i = 0; i < cells.colorTable->size(); ++i) {
            const StraightRgba& e = (*cells.colorTable)[i];
            if (!(e.r >= 0 && e.r <= 1 && e.g >= 0 && e.g <= 1 && e.b >= 0 && e.b <= 1 && e.a >= 0 && e.a <= 1))
              fail(fmt::format("color table entry {} is ({}, {}, {}, {}); expected r, g, b, a in [0, 1]", i, e.r, e.g,
                               e.b, e.a));
          }
        } else if constexpr (std::is_same_v<T, Rgb8Cells>) {
          if (!(cells.opacity >= 0 && cells.opacity <= 1))
            fail(fmt::format("RGB cells have opacity {}; expected 0 <= opacity <= 1", cells.opacity));
        } else if constexpr (std::is_same_v<T, Rgba8Cells>) {
        } else if constexpr (std::is_same_v<T, Float64Cells>) {
          if (cells.transfer == nullptr) fail("float64 cells need a transfer function");
          if (!(cells.valueMax > cells.valueMin) || !std::isfinite(cells.valueMin) || !std::isfinite(cells.valueMax))
            fail(fmt::format("value range [{}, {}]; expected finite min < max", cells.valueMin, cells.valueMax));
        } else {
          if (cells.transfer == nullptr) fail("float32 cells need a transfer function");
          if (!(cells.valueMax > cells.valueMin) || !std::isfinite(cells.valueMin) || !std::isfinite(cells.valueMax))
            fail(fmt::format("value range [{}, {}]; expected finite min < max", cells.valueMin, cells.valueMax));
        }
      },
      brick.cells);
}

}  // namespace kiln::render
