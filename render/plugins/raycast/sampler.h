// SPDX-License-Identifier: Apache-2.0
// Reconstruction of a brick's field between cell centres: trilinear (the
// default, and what the packet kernels do), nearest, cubic B-spline.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <vector>

#include "kiln/core/view.h"
#include "kiln/render/brick.h"

namespace kiln::render::raycast {

// Trilinear reconstruction over one brick's cells (ghosts included), for
// cells of `Channels` interleaved values of type T. Positions are given in
// local coordinates where the array's values sit on integers: u = (p - lo) /
// h - 0.5 + ghost for cell centres, (p - lo) / h + ghost for nodes, so a ray
// can step through them by adding a constant. Along a stretched axis the
// local coordinate is found from the sample positions instead (localAlong).
template <class T, int Channels>
class TrilinearSampler {
 public:
  TrilinearSampler(const T* values, const Brick& brick, float lowest, float highest)
      : values_(values), lowest_(lowest), highest_(highest) {
    const auto alloc = brick.allocatedSize();
    const Box3 box = brick.worldBox();
    const Vec3 h = brick.cellSize();
    const bool nodes = brick.centering == Centering::Node;
    for (int a = 0; a < 3; ++a) {
      last_[a] = alloc[a] - 1;
      invCell_[a] = 1.0 / h[a];
      shift_[a] = nodes ? brick.ghostWidth : brick.ghostWidth - 0.5;
      lo_[a] = box.lo[a];
      if (const double* c = brick.coordinates[a]) {
        // Where the array's values sit: cell centres between faces, or the nodes.
        // (A single value gets a second one cell on, so there is an interval to map.)
        std::vector<double> x(static_cast<std::size_t>(std::max<std::int64_t>(alloc[a], 2)));
        for (std::int64_t j = 0; j < alloc[a]; ++j)
          x[static_cast<std::size_t>(j)] = nodes ? c[j] : 0.5 * (c[j] + c[j + 1]);
        if (alloc[a] == 1) x[1] = x[0] + (nodes ? 1.0 : c[1] - c[0]);
        positions_[a] = std::move(x);
        // Gradients along a stretched axis use its mean spacing.
        invCell_[a] = static_cast<double>(positions_[a].size() - 1) / (positions_[a].back() - positions_[a].front());
      }
    }
    strideY_ = alloc[0];
    strideZ_ = alloc[0] * alloc[1];
  }

  const T* values() const { return values_; }
  std::int64_t strideY() const { return strideY_; }
  std::int64_t strideZ() const { return strideZ_; }
  std::int64_t cells() const { return strideZ_ * (last_[2] + 1); }

  void toLocal(Vec3 p, double (&u)[3]) const {
    for (int a = 0; a < 3; ++a) u[a] = (p[a] - lo_[a]) * invCell_[a] + shift_[a];
  }
  double cellScale(int axis) const { return invCell_[axis]; }  // local units per world unit (uniform axes)

  bool stretched() const { return !positions_[0].empty() || !positions_[1].empty() || !positions_[2].empty(); }
  // The local coordinate along axis a of world coordinate p. `cursor` is the
  // interval the previous call on this ray found (-1: none yet); a ray moves
  // monotonically along each axis, so finding the next is amortized O(1).
  double localAlong(int a, double p, std::int64_t& cursor) const {
    const std::vector<double>& x = positions_[a];
    if (x.empty()) return (p - lo_[a]) * invCell_[a] + shift_[a];
    const auto n = static_cast<std::int64_t>(x.size());
    if (cursor < 0 || cursor >= n - 1)
      cursor = std::clamp<std::int64_t>(std::upper_bound(x.begin(), x.end(), p) - x.begin() - 1, 0, n - 2);
    while (cursor > 0 && p < x[static_cast<std::size_t>(cursor)]) --cursor;
    while (cursor < n - 2 && p >= x[static_cast<std::size_t>(cursor + 1)]) ++cursor;
    const double x0 = x[static_cast<std::size_t>(cursor)], x1 = x[static_cast<std::size_t>(cursor + 1)];
    return static_cast<double>(cursor) + (p - x0) / (x1 - x0);  // beyond the ends: extrapolated, then clamped
  }
  void localStep(Vec3 direction, double step, double (&du)[3]) const {
    for (int a = 0; a < 3; ++a) du[a] = direction[a] * step * invCell_[a];
  }

  // The view's reconstruction; trilinear is operator() itself (and the packets').
  void reconstruct(Reconstruction mode, const float (&u)[3], float (&out)[Channels]) const {
    if (mode == Reconstruction::Nearest) return nearest(u, out);
    if (mode == Reconstruction::CubicBSpline) return cubicBSpline(u, out);
    (*this)(u, out);
  }

  void nearest(const float (&u)[3], float (&out)[Channels]) const {
    std::int64_t i[3];
    for (int a = 0; a < 3; ++a) i[a] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(u[a] + 0.5f)), 0, last_[a]);
    const T* v = values_ + (i[0] + i[1] * strideY_ + i[2] * strideZ_) * Channels;
    for (int c = 0; c < Channels; ++c) out[c] = static_cast<float>(v[c]);
  }

  // Uniform cubic B-spline over 4^3 cells (indices clamped at the array edge).
  void cubicBSpline(const float (&u)[3], float (&out)[Channels]) const {
    std::int64_t index[3][4];
    float weight[3][4];
    for (int a = 0; a < 3; ++a) {
      const float f0 = std::floor(u[a]);
      const float f = u[a] - f0;
      const auto i = static_cast<std::int64_t>(f0);
      const float g = 1.0f - f;
      weight[a][0] = g * g * g / 6.0f;
      weight[a][1] = (3.0f * f * f * f - 6.0f * f * f + 4.0f) / 6.0f;
      weight[a][2] = (-3.0f * f * f * f + 3.0f * f * f + 3.0f * f + 1.0f) / 6.0f;
      weight[a][3] = f * f * f / 6.0f;
      for (int k = 0; k < 4; ++k) index[a][k] = std::clamp<std::int64_t>(i - 1 + k, 0, last_[a]);
    }
    for (int c = 0; c < Channels; ++c) out[c] = 0;
    for (int z = 0; z < 4; ++z)
      for (int y = 0; y < 4; ++y) {
        const float wyz = weight[1][y] * weight[2][z];
        const T* row = values_ + (index[1][y] * strideY_ + index[2][z] * strideZ_) * Channels;
        for (int x = 0; x < 4; ++x)
          for (int c = 0; c < Channels; ++c)
            out[c] += weight[0][x] * wyz * static_cast<float>(row[index[0][x] * Channels + c]);
      }
  }

  void operator()(const float (&u)[3], float (&out)[Channels]) const {
    std::int64_t i0[3], i1[3];
    float w[3];
    for (int a = 0; a < 3; ++a) {
      // floor without the libm call: truncate, then fix negative fractions.
      std::int64_t i = static_cast<std::int64_t>(u[a]);
      if (static_cast<float>(i) > u[a]) --i;
      float frac = u[a] - static_cast<float>(i);
      // Without ghost cells the reconstruction clamps at the array edge.
      if (i < 0) i = 0, frac = 0.0f;
      if (i >= last_[a]) i = last_[a], frac = 0.0f;
      i0[a] = i;
      i1[a] = std::min(i + 1, last_[a]);
      w[a] = frac;
    }
    const std::int64_t base = i0[0] + i0[1] * strideY_ + i0[2] * strideZ_;
    const std::int64_t dx = (i1[0] - i0[0]), dy = (i1[1] - i0[1]) * strideY_, dz = (i1[2] - i0[2]) * strideZ_;
    const T* v = values_ + base * Channels;
    for (int c = 0; c < Channels; ++c) {
      const auto at = [&](std::int64_t offset) { return static_cast<float>(v[offset * Channels + c]); };
      const float c00 = at(0) + w[0] * (at(dx) - at(0));
      const float c10 = at(dy) + w[0] * (at(dx + dy) - at(dy));
      const float c01 = at(dz) + w[0] * (at(dx + dz) - at(dz));
      const float c11 = at(dy + dz) + w[0] * (at(dx + dy + dz) - at(dy + dz));
      const float c0 = c00 + w[1] * (c10 - c00);
      const float c1 = c01 + w[1] * (c11 - c01);
      out[c] = c0 + w[2] * (c1 - c0);
    }
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(out[0])) out[0] = careful(i0, i1, w);
    }
  }

 private:
  // The slow path, only when a corner is NaN or infinite. Values are clamped
  // to [lowest, highest] first, so an infinite cell classifies as the end of
  // the range instead of poisoning its neighbours with inf - inf = NaN.
  // Missing (NaN) cells are transparent over exactly their own extent: a
  // sample inside a missing cell is missing; one inside a valid cell
  // interpolates over the valid corners only.
  float careful(const std::int64_t (&i0)[3], const std::int64_t (&i1)[3], const float (&w)[3]) const {
    const auto at = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
      const float v = static_cast<float>(values_[(x + y * strideY_ + z * strideZ_) * Channels]);
      return v < lowest_ ? lowest_ : (v > highest_ ? highest_ : v);
    };
    const std::int64_t own[3] = {w[0] < 0.5f ? i0[0] : i1[0], w[1] < 0.5f ? i0[1] : i1[1], w[2] < 0.5f ? i0[2] : i1[2]};
    if (std::isnan(at(own[0], own[1], own[2]))) return std::numeric_limits<float>::quiet_NaN();
    float sum = 0, weight = 0;
    for (int corner = 0; corner < 8; ++corner) {
      const bool hx = corner & 1, hy = corner & 2, hz = corner & 4;
      const float v = at(hx ? i1[0] : i0[0], hy ? i1[1] : i0[1], hz ? i1[2] : i0[2]);
      if (std::isnan(v)) continue;
      const float k = (hx ? w[0] : 1 - w[0]) * (hy ? w[1] : 1 - w[1]) * (hz ? w[2] : 1 - w[2]);
      sum += k * v;
      weight += k;
    }
    return weight > 0 ? sum / weight : at(own[0], own[1], own[2]);
  }

  const T* values_;
  std::array<std::vector<double>, 3> positions_;  // stretched axes only
  float lowest_, highest_;
  std::int64_t last_[3];
  double invCell_[3], shift_[3], lo_[3];
  std::int64_t strideY_, strideZ_;
};

}  // namespace kiln::render::raycast
