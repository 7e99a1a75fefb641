// SPDX-License-Identifier: Apache-2.0
// Accuracy against an independent reference: on the reference scene (at
// 64^3 and 96x96 so it runs in a second), kiln at step 1/2 cell differs from
// a converged render (1/32 cell, double precision, the transfer function
// evaluated exactly) by no more than a plain double-precision trilinear
// caster at the same step 1/2 does.
#include "kiln_test.h"

#include <cmath>

#include "kiln/scenes/reference_scene.h"
#include "kiln/core/camera_rays.h"
#include "kiln/render/renderer.h"

namespace kiln::render {
namespace {

// A plain caster, written independently of kiln's: double precision,
// trilinear on cell centres (edges clamped), the transfer function evaluated
// at every sample, opacity corrected with pow.
RgbaImage plainCaster(const scenes::ReferenceScene& scene, const std::vector<float>& cells, int n, double stepCells) {
  const View& view = scene.view;
  const CameraRays rays(view);
  const double h = 2.0 / n, step = stepCells * h;
  const auto value = [&](double x, double y, double z) {
    const double u[3] = {(x + 1) / h - 0.5, (y + 1) / h - 0.5, (z + 1) / h - 0.5};
    int i0[3];
    double w[3];
    for (int a = 0; a < 3; ++a) {
      const double c = std::clamp(u[a], 0.0, n - 1.0);
      i0[a] = std::min(static_cast<int>(std::floor(c)), n - 2);
      w[a] = c - i0[a];
    }
    double v = 0;
    for (int corner = 0; corner < 8; ++corner) {
      const int dx = corner & 1, dy = (corner >> 1) & 1, dz = (corner >> 2) & 1;
      const double k = (dx ? w[0] : 1 - w[0]) * (dy ? w[1] : 1 - w[1]) * (dz ? w[2] : 1 - w[2]);
      v += k * cells[static_cast<std::size_t>((i0[0] + dx) + n * ((i0[1] + dy) + n * (i0[2] + dz)))];
    }
    return v;
  };
  RgbaImage image(view.width, view.height);
  for (int y = 0; y < view.height; ++y)
    for (int x = 0; x < view.width; ++x) {
      const Ray ray = rays.throughPixel(x, y);
      double t0, t1;
      if (!intersect(ray, {{-1, -1, -1}, {1, 1, 1}}, t0, t1)) continue;
      double r = 0, g = 0, b = 0, a = 0;
      for (double t = std::ceil(std::max(t0, 0.0) / step) * step; t < t1 && a < 0.99; t += step) {
        const Vec3 p = ray.origin + t * ray.direction;
        const StraightRgba c = scene.transfer.evaluate(static_cast<float>(value(p.x, p.y, p.z)));
        const double alpha = 1 - std::pow(1 - static_cast<double>(c.a), step / h), k = (1 - a) * alpha;
        r += k * c.r, g += k * c.g, b += k * c.b, a += k;
      }
      if (a >= 0.99) a = 1;  // a ray that terminates is opaque, as kiln defines early termination
      image.at(x, y) = {static_cast<float>(r), static_cast<float>(g), static_cast<float>(b), static_cast<float>(a)};
    }
  return image;
}

double rmse(const RgbaImage& a, const RgbaImage& b) {
  double sum = 0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) {
    const PremultipliedRgba &p = a.pixels[i], &q = b.pixels[i];
    sum += (p.r - q.r) * (p.r - q.r) + (p.g - q.g) * (p.g - q.g) + (p.b - q.b) * (p.b - q.b) + (p.a - q.a) * (p.a - q.a);
  }
  return std::sqrt(sum / (4.0 * static_cast<double>(a.pixels.size())));
}

TEST(Accuracy, KilnAtHalfACellIsAsCloseToConvergedAsAPlainCaster) {
  scenes::ReferenceScene scene = scenes::loadReferenceScene(scenes::builtinSceneName(), 1.0);
  constexpr int n = 64;
  scene.grid = scenes::unitCubeGrid(n);
  scene.view.width = scene.view.height = 96;
  scene.view.step = 0.5 * 2.0 / n;
  scene.view.opacityUnitLength = 2.0 / n;
  for (const char* volume : {"star", "ml"}) {
    const std::vector<float> cells = scenes::sampleCells(scenes::referenceField(volume), scene.grid, {{0, 0, 0}, {n, n, n}}, 0);
    const RgbaImage converged = plainCaster(scene, cells, n, 1.0 / 32);
    const RgbaImage plain = plainCaster(scene, cells, n, 0.5);
    // No ghost cells: kiln then clamps at the edge cells, as the plain caster does.
    const scenes::SampledBrick brick = scenes::sampleBrick(scenes::referenceField(volume), scene.grid, {{0, 0, 0}, {n, n, n}},
                                                       0, 0, scene.transfer);
    RgbaImage kiln(scene.view.width, scene.view.height);
    const PartialPlane p = createRenderer("raycast")->render(brick.brick, scene.view);
    for (int y = p.rect.y0; y < p.rect.y1; ++y)
      for (int x = p.rect.x0; x < p.rect.x1; ++x) kiln.at(x, y) = p.at(x, y);
    const double kilnError = rmse(kiln, converged), plainError = rmse(plain, converged);
    RecordProperty(std::string(volume) + "_rmse_kiln", std::to_string(kilnError));
    RecordProperty(std::string(volume) + "_rmse_plain", std::to_string(plainError));
    EXPECT_GT(plainError, 0.0) << volume;
    EXPECT_LE(kilnError, plainError * 1.05 + 1e-4) << volume << ": kiln " << kilnError << ", plain " << plainError;
  }
}

}  // namespace
}  // namespace kiln::render
