// SPDX-License-Identifier: Apache-2.0
#include "kiln/scenes/analytic_fields.h"

#include <cmath>
#include <numbers>

namespace kiln::scenes {

float StarField::valueAt(Vec3 p) const {
  const double r = length(p);
  if (r >= 1.0) return 0.0f;
  constexpr double pi = std::numbers::pi;
  const double theta = r > 0 ? std::acos(std::clamp(p.z / r, -1.0, 1.0)) : 0.0;
  const double phi = std::atan2(p.y, p.x);
  const double core = std::exp(-(r * r) / (0.28 * 0.28));
  // Shells pulse outwards; convection cells rotate in longitude.
  const double shells = 0.5 + 0.5 * std::sin(2 * pi * 5 * r - 1.5 * time);
  // sin^4(theta) cos(4 phi) is smooth through the poles (no seam on the axis).
  const double s2 = std::sin(theta) * std::sin(theta);
  const double cells = 0.5 + 0.5 * std::cos(3 * theta) * s2 * s2 * std::cos(4 * phi - 0.6 * time) +
                       0.25 * std::cos(2 * theta) * std::sin(5 * r + 0.8 * time);
  // The envelope fades to zero at the surface so the star has a soft limb.
  const double envelope = std::pow(std::sin(pi * std::min(r / 0.95, 1.0)), 0.6);
  const double value = 0.85 * core + 0.6 * envelope * shells * std::clamp(cells, 0.0, 1.0);
  return static_cast<float>(std::clamp(value, 0.0, 1.0));
}

// (f, r, g, b, a): dark red through orange and yellow to white. The example
// solvers in examples/ carry the same table, so their images match the demo's.
constexpr float kStarTransfer[][5] = {
    {0.00f, 0.25f, 0.02f, 0.00f, 0.000f}, {0.10f, 0.49f, 0.08f, 0.01f, 0.000f},
    {0.25f, 0.85f, 0.18f, 0.02f, 0.019f}, {0.30f, 0.88f, 0.25f, 0.04f, 0.025f},
    {0.50f, 1.00f, 0.55f, 0.08f, 0.075f}, {0.60f, 1.00f, 0.68f, 0.23f, 0.100f},
    {0.75f, 1.00f, 0.88f, 0.45f, 0.280f}, {0.85f, 1.00f, 0.93f, 0.65f, 0.400f},
    {1.00f, 1.00f, 1.00f, 0.95f, 0.800f},
};

render::TransferFunction StarField::transferFunction() {
  std::vector<render::TransferFunction::ColorPoint> color;
  std::vector<render::TransferFunction::OpacityPoint> opacity;
  for (const auto& p : kStarTransfer) {
    color.push_back({p[0], p[1], p[2], p[3]});
    opacity.push_back({p[0], p[4]});
  }
  return render::TransferFunction(std::move(color), std::move(opacity));
}

render::GridFrame unitCubeGrid(int cellsPerSide) {
  const double h = 2.0 / cellsPerSide;
  return {{-1, -1, -1}, {h, h, h}};
}

float marschnerLobb(Vec3 p) {
  constexpr double pi = std::numbers::pi, fM = 6, alpha = 0.25;
  const double r = std::sqrt(p.x * p.x + p.y * p.y);
  const double rho = std::cos(2 * pi * fM * std::cos(pi * r / 2));
  return static_cast<float>((1 - std::sin(pi * p.z / 2) + alpha * (1 + rho)) / (2 * (1 + alpha)));
}

float referenceStar(Vec3 p) {
  constexpr double pi = std::numbers::pi;
  const double r = length(p);
  if (r >= 1) return 0.0f;
  const double theta = std::acos(std::clamp(p.z / std::max(r, 1e-30), -1.0, 1.0));
  const double phi = std::atan2(p.y, p.x);
  return static_cast<float>(0.5 + 0.5 * std::sin(2 * pi * 8 * r) * std::cos(3 * theta) * std::cos(4 * phi));
}

std::vector<float> sampleCells(const ScalarField& field, const render::GridFrame& grid, const BrickExtent& extent,
                               int ghostWidth) {
  const std::int64_t nx = extent.size[0] + 2 * ghostWidth, ny = extent.size[1] + 2 * ghostWidth,
                     nz = extent.size[2] + 2 * ghostWidth;
  std::vector<float> cells(static_cast<std::size_t>(nx * ny * nz));
#pragma omp parallel for schedule(static)
  for (std::int64_t k = 0; k < nz; ++k)
    for (std::int64_t j = 0; j < ny; ++j)
      for (std::int64_t i = 0; i < nx; ++i) {
        const std::int64_t index[3] = {i, j, k};
        Vec3 centre;
        for (int a = 0; a < 3; ++a)
          centre[a] = grid.origin[a] +
                      (static_cast<double>(extent.origin[a] + index[a] - ghostWidth) + 0.5) * grid.cellSize[a];
        cells[static_cast<std::size_t>(i + nx * (j + ny * k))] = field(centre);
      }
  return cells;
}

SampledBrick sampleBrick(const ScalarField& field, const render::GridFrame& grid, const BrickExtent& extent,
                         int ghostWidth, std::uint32_t id, const render::TransferFunction& transfer) {
  SampledBrick b;
  b.cells = sampleCells(field, grid, extent, ghostWidth);
  b.brick.id = id;
  b.brick.cells = render::Float32Cells{b.cells.data(), 0.0f, 1.0f, &transfer};
  b.brick.size = extent.size;
  b.brick.ghostWidth = ghostWidth;
  b.brick.cellOrigin = extent.origin;
  b.brick.grid = grid;
  return b;
}

}  // namespace kiln::scenes
