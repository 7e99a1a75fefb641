// SPDX-License-Identifier: Apache-2.0
// Analytic fields that stand in for solver data (no data files): the demo's
// time-evolving star, and the volumes of the reference scene in
// ../shared/bench/scene.json (Marschner-Lobb and its "star").
#pragma once

#include <functional>
#include <vector>

#include "kiln/core/geometry.h"
#include "kiln/scenes/decomposition.h"
#include "kiln/render/brick.h"
#include "kiln/render/transfer_function.h"

namespace kiln::scenes {

// The demo's star on [-1, 1]^3: a hot core, an envelope of concentric shells
// stirred by rotating convection cells, nothing outside r = 1.
struct StarField {
  double time = 0;  // the pattern rotates and the shells pulse with time

  // Value in [0, 1] at world point p.
  float valueAt(Vec3 p) const;
  float operator()(Vec3 p) const { return valueAt(p); }

  // Dark red through orange and yellow to white; opacity rises with value.
  static render::TransferFunction transferFunction();
};

// World placement of an N^3 grid covering [-1, 1]^3.
render::GridFrame unitCubeGrid(int cellsPerSide);

// The reference scene's volumes, as scene.json defines them.
float marschnerLobb(Vec3 p);  // fM = 6, alpha = 0.25
float referenceStar(Vec3 p);  // r < 1: 0.5 + 0.5 sin(2 pi 8 r) cos(3 theta) cos(4 phi)

using ScalarField = std::function<float(Vec3)>;

// The brick's cells and `ghostWidth` ghost layers sampled at cell centres,
// x fastest: what a solver rank would hold.
std::vector<float> sampleCells(const ScalarField& field, const render::GridFrame& grid, const BrickExtent& extent,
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
SampledBrick sampleBrick(const ScalarField& field, const render::GridFrame& grid, const BrickExtent& extent,
                         int ghostWidth, std::uint32_t id, const render::TransferFunction& transfer);

}  // namespace kiln::scenes
