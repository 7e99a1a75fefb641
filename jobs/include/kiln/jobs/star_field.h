// SPDX-License-Identifier: Apache-2.0
// An analytic, time-evolving star-like field on [-1, 1]^3: a hot core, an
// envelope of concentric shells stirred by rotating convection cells, and
// nothing outside r = 1. The demo and the tests render it; no data files.
#pragma once

#include <vector>

#include "kiln/core/geometry.h"
#include "kiln/jobs/decomposition.h"
#include "kiln/render/brick.h"
#include "kiln/render/transfer_function.h"

namespace kiln::jobs {

struct StarField {
  double time = 0;  // the pattern rotates and the shells pulse with time

  // Value in [0, 1] at world point p.
  float valueAt(Vec3 p) const;

  // Dark red through orange and yellow to white; opacity rises with value.
  static render::TransferFunction transferFunction();
};

// World placement of an N^3 grid covering [-1, 1]^3.
render::GridFrame unitCubeGrid(int cellsPerSide);

// The brick's cells and `ghostWidth` ghost layers sampled at cell centres,
// x fastest: what a solver rank would hold.
std::vector<float> sampleCells(const StarField& field, const render::GridFrame& grid, const BrickExtent& extent,
                               int ghostWidth);

// One solver rank's share of the star: its cells (ghosts included) and the
// Brick that views them. Movable, not copyable (the Brick points into cells).
struct SampledBrick {
  std::vector<float> cells;
  render::Brick brick;

  SampledBrick() = default;
  SampledBrick(SampledBrick&&) = default;
  SampledBrick& operator=(SampledBrick&&) = default;
  SampledBrick(const SampledBrick&) = delete;
  SampledBrick& operator=(const SampledBrick&) = delete;
};

// Float32 cells over [0, 1], classified by `transfer` (which must outlive it).
SampledBrick sampleBrick(const StarField& field, const render::GridFrame& grid, const BrickExtent& extent,
                         int ghostWidth, std::uint32_t id, const render::TransferFunction& transfer);

}  // namespace kiln::jobs
