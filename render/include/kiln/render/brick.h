// SPDX-License-Identifier: Apache-2.0
// A Brick is a non-owning, typed view of the cells one solver rank owns, with
// the ghost layers around them and the brick's place in the global grid.
#pragma once

#include <array>
#include <cstdint>
#include <variant>

#include "kiln/core/geometry.h"
#include "kiln/render/transfer_function.h"

namespace kiln::render {

// 1-byte values scaled to a 256-entry color table (Srend's native cell).
struct ScaledByteCells {
  const std::uint8_t* values = nullptr;
  const ColorTable* colorTable = nullptr;
};

// float32 values; [valueMin, valueMax] maps to the transfer function's [0, 1].
struct Float32Cells {
  const float* values = nullptr;
  float valueMin = 0;
  float valueMax = 1;
  const TransferFunction* transfer = nullptr;
};

// float64 values (solvers' real(8) fields), as Float32Cells: the renderer
// converts a brick to float once per prepare and renders that.
struct Float64Cells {
  const double* values = nullptr;
  double valueMin = 0;
  double valueMax = 1;
  const TransferFunction* transfer = nullptr;
};

// 3 bytes per cell: straight RGB (imagery, embedded solids), one opacity for
// all cells (per opacityUnitLength; 1 makes an opaque solid).
struct Rgb8Cells {
  const std::uint8_t* values = nullptr;  // r, g, b interleaved
  float opacity = 1;
};

// 4 bytes per cell: straight RGBA, alpha per opacityUnitLength.
struct Rgba8Cells {
  const std::uint8_t* values = nullptr;  // r, g, b, a interleaved
};

using BrickCells = std::variant<ScaledByteCells, Float32Cells, Float64Cells, Rgb8Cells, Rgba8Cells>;

// Where the values sit: at cell centres (the brick's box is its cells'
// faces), or at grid nodes (the box spans its first owned node to the first
// node of the next brick, or to the domain's last node).
enum class Centering : std::uint8_t { Cell = 0, Node = 1 };

// Where the global level-0 grid sits in world space: cell (i, j, k) of level
// 0 covers origin + [i, i+1) * cellSize.x, and so on.
struct GridFrame {
  Vec3 origin{0, 0, 0};
  Vec3 cellSize{1, 1, 1};
};

// Limits on what a brick's description may say, so a wrong value is refused
// before it sizes an allocation or overflows an index: ghost layers per side
// (kiln's reconstructions read at most 2; solvers keep 1 to 6), cells per
// axis, and cells of the whole array (ghosts included).
inline constexpr int kMaxGhostWidth = 16;
inline constexpr int kMaxBrickSide = 1 << 30;
inline constexpr double kMaxBrickCells = 0x1p48;

struct Brick {
  std::uint32_t id = 0;  // unique within a dump step (usually the rank)
  BrickCells cells;
  // Cells owned per axis, ghosts excluded. The array in memory holds
  // (size + 2 * ghostWidth) cells per axis, x fastest (Fortran order).
  std::array<int, 3> size{0, 0, 0};
  int ghostWidth = 0;
  // Index of the first owned cell, counted in this brick's own cells.
  std::array<std::int64_t, 3> cellOrigin{0, 0, 0};
  // Positive: cells are 1/amrFactor of a level-0 cell; negative: |amrFactor|
  // level-0 cells wide. 0 is invalid.
  int amrFactor = 1;
  GridFrame grid;
  Centering centering = Centering::Cell;
  // Level-0 cells (nodes) of the whole grid per axis; 0: unknown. A
  // node-centred brick's box stops at the domain's last node.
  std::array<std::int64_t, 3> domainCells{0, 0, 0};
  // Stretched axes: per axis null (uniform, grid.cellSize), or the positions
  // of the array's cell faces (cell-centred: allocated + 1 values) or nodes
  // (node-centred: allocated values), ascending, ghosts included; every brick
  // must hold the same global values. Needs amrFactor 1.
  std::array<const double*, 3> coordinates{nullptr, nullptr, nullptr};

  bool stretched() const { return coordinates[0] || coordinates[1] || coordinates[2]; }

  // World edge length of this brick's cells.
  Vec3 cellSize() const;
  // World box of the owned cells (half-open).
  Box3 worldBox() const;
  std::array<std::int64_t, 3> allocatedSize() const {
    return {size[0] + 2 * ghostWidth, size[1] + 2 * ghostWidth, size[2] + 2 * ghostWidth};
  }
};

// Throws InvalidArgument naming the brick and what is wrong.
void validate(const Brick& brick);

}  // namespace kiln::render
