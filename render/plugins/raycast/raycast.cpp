// SPDX-License-Identifier: Apache-2.0
// The "raycast" renderer: emission-absorption ray casting, front to back.
//
// | parameter (View)   | meaning                                             |
// |--------------------|-----------------------------------------------------|
// | step               | world distance between samples, t = k * step        |
// | opacityUnitLength  | length over which a table alpha is the opacity      |
// | earlyTermination   | stop a ray once its opacity reaches this (1: off)   |
// | clipBox, near, far | samples outside are skipped                          |
//
// Exact across bricks: every brick walks the same global lattice of samples
// along bit-identical rays and keeps only the samples inside its own
// half-open box, so each sample is taken by exactly one brick. Values are
// reconstructed trilinearly from cell centres, reading ghost cells near faces.
#include <cmath>
#include <vector>

#include <omp.h>

#include "kiln/render/camera.h"
#include "kiln/render/renderer.h"

namespace kiln::render {
namespace {

// Premultiplied, step-corrected classification table, linearly interpolated.
class ClassificationTable {
 public:
  ClassificationTable(const BrickCells& cells, const View& view) {
    const double exponent = view.step / view.opacityUnitLength;
    // Exact for tiny and huge steps: 1 - (1 - a)^e = -expm1(e * log1p(-a)).
    const auto corrected = [&](StraightRgba c) {
      const double a = std::clamp(static_cast<double>(c.a), 0.0, 1.0);
      const float alpha = a >= 1.0 ? 1.0f : static_cast<float>(-std::expm1(exponent * std::log1p(-a)));
      return PremultipliedRgba{alpha * c.r, alpha * c.g, alpha * c.b, alpha};
    };
    if (const auto* bytes = std::get_if<ScaledByteCells>(&cells)) {
      entries_.reserve(256);
      for (const StraightRgba& c : *bytes->colorTable) entries_.push_back(corrected(c));
      offset_ = 0.0f;
      scale_ = 1.0f;
    } else {
      const auto& floats = std::get<Float32Cells>(cells);
      constexpr int kEntries = 4096;
      entries_.reserve(kEntries);
      for (int i = 0; i < kEntries; ++i)
        entries_.push_back(corrected(floats.transfer->evaluate(static_cast<float>(i) / (kEntries - 1))));
      scale_ = static_cast<float>(kEntries - 1) / (floats.valueMax - floats.valueMin);
      offset_ = -floats.valueMin * scale_;
    }
  }

  // value is a cell value (already interpolated); NaN has been rejected.
  PremultipliedRgba lookup(float value) const {
    const float last = static_cast<float>(entries_.size() - 1);
    const float pos = std::clamp(value * scale_ + offset_, 0.0f, last);
    const auto i = static_cast<std::size_t>(pos);
    const std::size_t j = std::min(i + 1, entries_.size() - 1);
    const float w = pos - static_cast<float>(i);
    const PremultipliedRgba &p = entries_[i], &q = entries_[j];
    return {p.r + w * (q.r - p.r), p.g + w * (q.g - p.g), p.b + w * (q.b - p.b), p.a + w * (q.a - p.a)};
  }

 private:
  std::vector<PremultipliedRgba> entries_;
  float scale_ = 1, offset_ = 0;
};

// Trilinear reconstruction over one brick's cells (ghosts included).
template <class T>
class TrilinearSampler {
 public:
  // Cell values are clamped to [lowest, highest] before interpolation, so an
  // infinite cell classifies as the end of the range instead of poisoning its
  // neighbours with inf - inf = NaN. NaN stays NaN (and is skipped).
  TrilinearSampler(const T* values, const Brick& brick, float lowest, float highest)
      : values_(values), lowest_(lowest), highest_(highest) {
    const auto alloc = brick.allocatedSize();
    const Box3 box = brick.worldBox();
    const Vec3 h = brick.cellSize();
    for (int a = 0; a < 3; ++a) {
      last_[a] = alloc[a] - 1;
      invCell_[a] = 1.0 / h[a];
      // Local coordinate u = (p - lo) / h - 0.5 + ghost puts cell centres on integers.
      shift_[a] = brick.ghostWidth - 0.5;
      lo_[a] = box.lo[a];
    }
    strideY_ = alloc[0];
    strideZ_ = alloc[0] * alloc[1];
  }

  float operator()(Vec3 p) const {
    std::int64_t i0[3], i1[3];
    float w[3];
    for (int a = 0; a < 3; ++a) {
      const double u = (p[a] - lo_[a]) * invCell_[a] + shift_[a];
      const double fl = std::floor(u);
      std::int64_t i = static_cast<std::int64_t>(fl);
      float frac = static_cast<float>(u - fl);
      // Without ghost cells the reconstruction clamps at the array edge.
      if (i < 0) i = 0, frac = 0.0f;
      if (i >= last_[a]) i = last_[a], frac = 0.0f;
      i0[a] = i;
      i1[a] = std::min(i + 1, last_[a]);
      w[a] = frac;
    }
    const auto at = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
      const float v = static_cast<float>(values_[x + y * strideY_ + z * strideZ_]);
      return v < lowest_ ? lowest_ : (v > highest_ ? highest_ : v);
    };
    const float c00 = at(i0[0], i0[1], i0[2]) + w[0] * (at(i1[0], i0[1], i0[2]) - at(i0[0], i0[1], i0[2]));
    const float c10 = at(i0[0], i1[1], i0[2]) + w[0] * (at(i1[0], i1[1], i0[2]) - at(i0[0], i1[1], i0[2]));
    const float c01 = at(i0[0], i0[1], i1[2]) + w[0] * (at(i1[0], i0[1], i1[2]) - at(i0[0], i0[1], i1[2]));
    const float c11 = at(i0[0], i1[1], i1[2]) + w[0] * (at(i1[0], i1[1], i1[2]) - at(i0[0], i1[1], i1[2]));
    const float c0 = c00 + w[1] * (c10 - c00);
    const float c1 = c01 + w[1] * (c11 - c01);
    return c0 + w[2] * (c1 - c0);
  }

 private:
  const T* values_;
  float lowest_, highest_;
  std::int64_t last_[3];
  double invCell_[3], shift_[3], lo_[3];
  std::int64_t strideY_, strideZ_;
};

class RaycastRenderer final : public Renderer {
 public:
  std::string_view name() const override { return "raycast"; }

 protected:
  void renderInto(const RenderRequest& request, PartialPlane& partial) const override {
    std::visit(
        [&](const auto& cells) {
          using T = std::decay_t<decltype(cells)>;
          if constexpr (std::is_same_v<T, Float32Cells>) {
            castRays(request, TrilinearSampler<float>(cells.values, request.brick, cells.valueMin, cells.valueMax),
                     ClassificationTable(request.brick.cells, request.view), partial);
          } else {
            castRays(request, TrilinearSampler<std::uint8_t>(cells.values, request.brick, 0.0f, 255.0f),
                     ClassificationTable(request.brick.cells, request.view), partial);
          }
        },
        request.brick.cells);
  }

 private:
  template <class Sampler>
  static void castRays(const RenderRequest& request, const Sampler& sample, const ClassificationTable& table,
                       PartialPlane& partial) {
    const View& view = request.view;
    const CameraRays rays(view);
    const Box3 owned = intersect(partial.brickBox, view.clipBox);
    const PixelRect rect = partial.rect;
    const int threads = request.threads > 0 ? request.threads : omp_get_max_threads();
    const float stopAt = static_cast<float>(view.earlyTermination);

#pragma omp parallel for num_threads(threads) schedule(dynamic, 1)
    for (int y = rect.y0; y < rect.y1; ++y) {
      for (int x = rect.x0; x < rect.x1; ++x) {
        const Ray ray = rays.throughPixel(x, y);
        double tEnter, tExit;
        if (!intersect(ray, owned, tEnter, tExit)) continue;
        tEnter = std::max(tEnter, view.nearDistance);
        tExit = std::min(tExit, view.farDistance);
        if (tEnter > tExit) continue;
        // One lattice index of slack each side; the ownership test decides.
        const auto kFirst = static_cast<std::int64_t>(std::ceil(tEnter / view.step)) - 1;
        const auto kLast = static_cast<std::int64_t>(std::floor(tExit / view.step)) + 1;
        PremultipliedRgba acc;
        for (std::int64_t k = kFirst; k <= kLast; ++k) {
          const double t = static_cast<double>(k) * view.step;
          if (t < view.nearDistance || t >= view.farDistance) continue;
          const Vec3 p = ray.origin + t * ray.direction;
          if (!owned.contains(p)) continue;
          const float value = sample(p);
          if (std::isnan(value)) continue;  // missing data is transparent
          acc = over(acc, table.lookup(value));
          if (acc.a >= stopAt) break;
        }
        partial.at(x, y) = acc;
      }
    }
  }
};

}  // namespace

void registerRaycast() {
  registerRenderer("raycast", [] { return std::make_unique<RaycastRenderer>(); });
}

}  // namespace kiln::render
