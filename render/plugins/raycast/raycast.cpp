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
#include <cstdlib>
#include <limits>
#include <optional>
#include <vector>

#include <omp.h>

#ifndef KILN_RAYCAST_EFFECTS
#define KILN_RAYCAST_EFFECTS 1
#define KILN_RAYCAST_NAME "raycast"
#define KILN_RAYCAST_REGISTER registerRaycast
#endif
#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

#include "kiln/core/camera_rays.h"
#include "kiln/render/renderer.h"

namespace kiln::render {
namespace {

// 1 - (1 - a)^e, exact for tiny and huge e: -expm1(e * log1p(-a)).
float correctedAlpha(double a, double exponent) {
  a = std::clamp(a, 0.0, 1.0);
  return a >= 1.0 ? 1.0f : static_cast<float>(-std::expm1(exponent * std::log1p(-a)));
}

// Premultiplied, step-corrected entries, linearly interpolated by position.
class CorrectedTable {
 public:
  void add(StraightRgba c, double exponent) {
    const float alpha = correctedAlpha(c.a, exponent);
    entries_.push_back({alpha * c.r, alpha * c.g, alpha * c.b, alpha});
  }
  // `factor` entries per entry, linearly interpolated: a nearest lookup in
  // the result is within 1/(2 factor) of an entry step of the interpolation.
  CorrectedTable refined(int factor) const {
    CorrectedTable fine;
    for (std::size_t i = 0; i + 1 < entries_.size(); ++i)
      for (int s = 0; s < factor; ++s) {
        const float w = static_cast<float>(s) / static_cast<float>(factor);
        const PremultipliedRgba &p = entries_[i], &q = entries_[i + 1];
        fine.entries_.push_back({p.r + w * (q.r - p.r), p.g + w * (q.g - p.g), p.b + w * (q.b - p.b), p.a + w * (q.a - p.a)});
      }
    fine.entries_.push_back(entries_.back());
    return fine;
  }
  std::size_t size() const { return entries_.size(); }
  const float* data() const { return &entries_.front().r; }  // r, g, b, a per entry
  // The entry nearest to pos in [0, size - 1]: one load per channel (the
  // tables are fine enough that interpolating between entries buys nothing).
  const PremultipliedRgba& at(float pos) const { return entries_[static_cast<std::size_t>(pos + 0.5f)]; }

 private:
  std::vector<PremultipliedRgba> entries_;
};

// Trilinear reconstruction over one brick's cells (ghosts included), for
// cells of `Channels` interleaved values of type T. Positions are given in
// local coordinates u = (p - lo) / h - 0.5 + ghost, where cell centres sit on
// integers, so a ray can step through them by adding a constant.
template <class T, int Channels>
class TrilinearSampler {
 public:
  TrilinearSampler(const T* values, const Brick& brick, float lowest, float highest)
      : values_(values), lowest_(lowest), highest_(highest) {
    const auto alloc = brick.allocatedSize();
    const Box3 box = brick.worldBox();
    const Vec3 h = brick.cellSize();
    for (int a = 0; a < 3; ++a) {
      last_[a] = alloc[a] - 1;
      invCell_[a] = 1.0 / h[a];
      shift_[a] = brick.ghostWidth - 0.5;
      lo_[a] = box.lo[a];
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
  double cellScale(int axis) const { return invCell_[axis]; }  // local units per world unit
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
  float lowest_, highest_;
  std::int64_t last_[3];
  double invCell_[3], shift_[3], lo_[3];
  std::int64_t strideY_, strideZ_;
};

// Empty-space skipping: min/max of the values per block of kSize^3 cells
// (one more cell per axis, as trilinear reads it), marked empty when the
// classification gives alpha 0 over the whole range. A sample whose cell
// lies in an empty block contributes exactly nothing, so skipping it is exact.
class MacrocellGrid {
 public:
  static constexpr int kShift = 2;
  static constexpr int kSize = 1 << kShift;

  template <class T, class Transparent>
  MacrocellGrid(const T* values, const std::array<std::int64_t, 3>& alloc, const Transparent& transparent) {
    for (int a = 0; a < 3; ++a) count_[a] = std::max<std::int64_t>(1, (alloc[a] - 1 + kSize - 1) / kSize);
    empty_.assign(static_cast<std::size_t>(count_[0] * count_[1] * count_[2]) + 4, 0);
    const std::int64_t sy = alloc[0], sz = alloc[0] * alloc[1];
#pragma omp parallel for collapse(2) schedule(static)
    for (std::int64_t mz = 0; mz < count_[2]; ++mz)
      for (std::int64_t my = 0; my < count_[1]; ++my)
        for (std::int64_t mx = 0; mx < count_[0]; ++mx) {
          float lo = std::numeric_limits<float>::infinity(), hi = -lo;
          for (std::int64_t z = mz * kSize; z <= std::min((mz + 1) * kSize, alloc[2] - 1); ++z)
            for (std::int64_t y = my * kSize; y <= std::min((my + 1) * kSize, alloc[1] - 1); ++y)
              for (std::int64_t x = mx * kSize; x <= std::min((mx + 1) * kSize, alloc[0] - 1); ++x) {
                const float v = static_cast<float>(values[x + y * sy + z * sz]);
                if (std::isnan(v)) continue;
                lo = std::min(lo, v), hi = std::max(hi, v);
              }
          empty_[static_cast<std::size_t>(mx + count_[0] * (my + count_[1] * mz))] = lo > hi || transparent(lo, hi);
        }
  }

  const std::uint8_t* flags() const { return empty_.data(); }  // padded: 4-byte gathers stay inside
  const std::int64_t (&counts() const)[3] { return count_; }

  // The block of local position u, and whether it is empty.
  bool emptyAt(const float (&u)[3], std::int64_t (&m)[3]) const {
    for (int a = 0; a < 3; ++a) {
      std::int64_t i = static_cast<std::int64_t>(u[a]);
      if (static_cast<float>(i) > u[a]) --i;
      m[a] = std::clamp<std::int64_t>(i < 0 ? 0 : i / kSize, 0, count_[a] - 1);
    }
    return empty_[static_cast<std::size_t>(m[0] + count_[0] * (m[1] + count_[1] * m[2]))];
  }

  // Samples u + j du, j = 0, 1, ..., that surely stay in block m (at least 1).
  std::int64_t stepsInside(const float (&u)[3], const float (&du)[3], const std::int64_t (&m)[3]) const {
    float steps = std::numeric_limits<float>::infinity();
    for (int a = 0; a < 3; ++a) {
      if (du[a] > 0) steps = std::min(steps, (static_cast<float>((m[a] + 1) * kSize) - u[a]) / du[a]);
      else if (du[a] < 0) steps = std::min(steps, (u[a] - static_cast<float>(m[a] * kSize)) / -du[a]);
    }
    // A margin keeps float rounding from stepping over a sample of the next block.
    return std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(std::min(steps, 1e9f) - 1e-3f)));
  }

 private:
  std::int64_t count_[3];
  std::vector<std::uint8_t> empty_;
};

// Scalar cells: interpolate the value, then classify through a table
// (post-classification). 1-byte cells index their 256-entry color table;
// float cells map [valueMin, valueMax] onto 4096 samples of the transfer function.
template <class T>
class ScalarClassifier {
 public:
  ScalarClassifier(const T* values, const Brick& brick, float valueMin, float valueMax, CorrectedTable table,
                   Reconstruction mode)
      : sample_(values, brick, valueMin, valueMax), table_(std::move(table)), mode_(mode), valueMin_(valueMin),
        valueRange_(valueMax - valueMin) {
    scale_ = static_cast<float>(table_.size() - 1) / (valueMax - valueMin);
    offset_ = -valueMin * scale_;
    // Nonzero-alpha entries counted up to each index: any in [i, j] in O(1).
    std::vector<std::uint32_t> opaque(table_.size() + 1, 0);
    for (std::size_t i = 0; i < table_.size(); ++i) opaque[i + 1] = opaque[i] + (table_.at(static_cast<float>(i)).a > 0);
    const float last = static_cast<float>(table_.size() - 1);
    macrocells_.emplace(values, brick.allocatedSize(), [&](float lo, float hi) {
      const float a = std::clamp(lo * scale_ + offset_, 0.0f, last), b = std::clamp(hi * scale_ + offset_, 0.0f, last);
      const auto i = static_cast<std::size_t>(std::floor(a)), j = static_cast<std::size_t>(std::ceil(b));
      return opaque[j + 1] == opaque[i];
    });
  }
  // A cubic B-spline reads a cell beyond the blocks' value ranges: no skipping.
  const MacrocellGrid* macrocells() const { return mode_ == Reconstruction::CubicBSpline ? nullptr : &*macrocells_; }
  const CorrectedTable& table() const { return table_; }
  Reconstruction mode() const { return mode_; }
  // The reconstructed value (NaN where data is missing), and its place in the range.
  float value(const float (&u)[3]) const {
    float v[1];
    if (mode_ == Reconstruction::Trilinear) sample_(u, v);
    else sample_.reconstruct(mode_, u, v);
    return v[0];
  }
  float normalized(float v) const { return std::clamp((v - valueMin_) / valueRange_, 0.0f, 1.0f); }
  PremultipliedRgba classify(float v) const {
    return table_.at(std::clamp(v * scale_ + offset_, 0.0f, static_cast<float>(table_.size() - 1)));
  }
  float scale() const { return scale_; }
  float offset() const { return offset_; }
  const TrilinearSampler<T, 1>& sampler() const { return sample_; }
  // False when the sample is missing data (NaN): it is skipped.
  bool operator()(const float (&u)[3], PremultipliedRgba& out) const {
    const float v = value(u);
    if (std::isnan(v)) return false;
    out = classify(v);
    return true;
  }

 private:
  TrilinearSampler<T, 1> sample_;
  CorrectedTable table_;
  Reconstruction mode_;
  float valueMin_, valueRange_;
  float scale_, offset_;
  std::optional<MacrocellGrid> macrocells_;
};

// RGB and RGBA byte cells: interpolate the straight colour, correct alpha
// through a 256-entry table refined 8x (the interpolated alpha falls between
// byte levels).
template <int Channels>
class ColorClassifier {
 public:
  ColorClassifier(const std::uint8_t* values, const Brick& brick, float opacity, double exponent, Reconstruction mode)
      : sample_(values, brick, 0.0f, 255.0f), mode_(mode) {
    CorrectedTable levels;
    for (int i = 0; i < 256; ++i)
      levels.add({1, 1, 1, Channels == 4 ? static_cast<float>(i) / 255.0f : opacity}, exponent);
    alpha_ = levels.refined(kRefine);
  }
  const TrilinearSampler<std::uint8_t, Channels>& sampler() const { return sample_; }
  const MacrocellGrid* macrocells() const { return nullptr; }
  bool operator()(const float (&u)[3], PremultipliedRgba& out) const {
    float v[Channels];
    sample_.reconstruct(mode_, u, v);
    const float a = alpha_.at(Channels == 4 ? v[3] * kRefine : 0.0f).a;
    const float k = a / 255.0f;
    out = {k * v[0], k * v[1], k * v[2], a};
    return true;
  }

 private:
  static constexpr int kRefine = 8;
  TrilinearSampler<std::uint8_t, Channels> sample_;
  Reconstruction mode_;
  CorrectedTable alpha_;
};

// Front-to-back "over" of one sample into a ray, in two regimes so neither
// thin nor thick material loses precision in float: below half opacity the
// alpha accumulates (a += (1 - a) s.a keeps tiny opacities), above it the
// transmittance does (T -= T s.a keeps T's relative precision near 0, where
// a += ... would stall at float's spacing below 1). At the switch T = 1 - a
// exactly. The packet kernels do the same per lane, compensation included.
struct Compensation {
  float r = 0, g = 0, b = 0;
};

inline void kahanAdd(float& sum, float& comp, float term) {
  const float y = term - comp, t = sum + y;
  comp = (t - sum) - y;
  sum = t;
}

inline void accumulate(PremultipliedRgba& acc, float& transmittance, Compensation& c, const PremultipliedRgba& s) {
  const bool thick = acc.a >= 0.5f;
  const float transmit = thick ? transmittance : 1.0f - acc.a;
  // Colour sums are compensated (Kahan): thousands of tiny terms behind
  // thick material would otherwise round away against a sum near 1.
  kahanAdd(acc.r, c.r, transmit * s.r), kahanAdd(acc.g, c.g, transmit * s.g), kahanAdd(acc.b, c.b, transmit * s.b);
  if (thick) {
    transmittance = std::fma(-transmittance, s.a, transmittance);
    acc.a = 1.0f - transmittance;
  } else {
    acc.a = std::fma(transmit, s.a, acc.a);
    transmittance = 1.0f - acc.a;
  }
}

// The parameter intervals [t0, t1) of a ray inside the view's clipping:
// near/far, half-spaces, the sphere clip and the request's shell layer. At
// most two (a shell cuts a ray through its hole in two). Every brick
// computes the same intervals for the same ray, so clipping stays exact
// across bricks.
int clipIntervals(const Ray& ray, const View& view, std::uint32_t layer, double (&t0)[2], double (&t1)[2]) {
  double lo = view.nearDistance, hi = view.farDistance;
  for (const HalfSpace& h : view.halfSpaces) {
    const double dn = dot(h.normal, ray.direction), at = dot(h.normal, h.point - ray.origin);
    if (dn > 0) lo = std::max(lo, at / dn);
    else if (dn < 0) hi = std::min(hi, at / dn);
    else if (at > 0) return 0;  // parallel and outside
  }
  double inner = view.sphereClip.innerRadius, outer = view.sphereClip.outerRadius;
  if (view.shellRadii.size() >= 2) {
    inner = std::max(inner, view.shellRadii[layer]);
    outer = std::min(outer, view.shellRadii[layer + 1]);
  }
  // Where the ray is within radius r of the centre: [tA, tB).
  const Vec3 oc = ray.origin - view.sphereClip.centre;
  const double b = dot(ray.direction, oc), c0 = dot(oc, oc);
  const auto ball = [&](double r, double& tA, double& tB) {
    const double disc = b * b - (c0 - r * r);
    if (!(disc > 0)) return false;
    const double root = std::sqrt(disc);
    tA = -b - root, tB = -b + root;
    return true;
  };
  if (outer < Box3::kInf) {
    double tA, tB;
    if (!ball(outer, tA, tB)) return 0;
    lo = std::max(lo, tA), hi = std::min(hi, tB);
  }
  if (!(lo < hi)) return 0;
  double tC, tD;
  if (inner > 0 && ball(inner, tC, tD) && tC < hi && tD > lo) {
    int n = 0;
    if (lo < tC) t0[n] = lo, t1[n] = tC, ++n;
    if (tD < hi) t0[n] = tD, t1[n] = hi, ++n;
    return n;
  }
  t0[0] = lo, t1[0] = hi;
  return 1;
}

// First and last lattice index k with lo <= k * step < hi (k * step exactly as every brick computes it).
bool latticeRange(double lo, double hi, double step, std::int64_t& kA, std::int64_t& kB) {
  if (!(hi > lo)) return false;
  kA = static_cast<std::int64_t>(std::ceil(std::max(lo, -1e300) / step));
  while (static_cast<double>(kA) * step < lo) ++kA;
  while (static_cast<double>(kA - 1) * step >= lo) --kA;
  if (hi >= Box3::kInf) {
    kB = std::numeric_limits<std::int64_t>::max() / 2;
    return true;
  }
  kB = static_cast<std::int64_t>(std::ceil(hi / step));
  while (static_cast<double>(kB) * step >= hi) --kB;
  while (static_cast<double>(kB + 1) * step < hi) ++kB;
  return kA <= kB;
}

// ---- Ray packets (AVX2 + FMA, chosen at run time) ---------------------------
// Eight neighbouring rays of a row march together, each at its own pace
// (empty-space jumps differ per lane), for float cells with ghosts. A lane
// that meets a NaN or infinite cell, or a ray cut in two by a shell, is left
// to the scalar loop, which gives it the same result.

// What a packet kernel instantiation does beyond emission-absorption.
constexpr int kPacketPlain = 0, kPacketDepthCue = 1, kPacketMaximumIntensity = 2;

struct PacketLane {
  bool active = false;
  std::int64_t steps = 0;  // samples in the lane's run
  float u0[3]{}, du[3]{};
  float t0 = 0;  // ray parameter of the run's first sample (depth cueing)
};

struct PacketContext {
  const void* values;      // float or std::uint8_t cells
  int lastReadable;        // 1-byte cells: the last index a 4-byte gather may start at
  int strideY, strideZ;
  const float* table;  // premultiplied r, g, b, a per entry
  int tableLast;
  float scale, offset;
  const std::uint8_t* empty;  // may be null
  int blocks[3];
  float stopAt;
  // Depth cueing, the one effect the packets do (cue 0: off): colour times
  // 1 - cue * clamp((t - cueNear) * cueScale, 0, 1), t = t0 + j * step.
  float cue = 0, cueNear = 0, cueScale = 0, step = 0;
};

bool cpuHasAvx512() {
#if defined(__x86_64__) || defined(__i386__)
  static const bool avx512 = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512f") && std::getenv("KILN_SCALAR") == nullptr &&
           std::getenv("KILN_NO_AVX512") == nullptr;
  }();
  return avx512;
#else
  return false;
#endif
}

bool cpuHasAvx2() {
#if defined(__x86_64__) || defined(__i386__)
  static const bool avx2 = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") && std::getenv("KILN_SCALAR") == nullptr;
  }();
  return avx2;
#else
  return false;
#endif
}

#if defined(__x86_64__) || defined(__i386__)
#define KILN_AVX2 __attribute__((target("avx2,fma"), always_inline)) inline
KILN_AVX2 __m256i blockOf(__m256i i, int n) {
  return _mm256_min_epi32(_mm256_max_epi32(_mm256_srai_epi32(i, MacrocellGrid::kShift), _mm256_setzero_si256()),
                          _mm256_set1_epi32(n - 1));
}
// Steps until u leaves [8 blk, 8 blk + 8) along one axis (1e9 when d = 0).
KILN_AVX2 __m256 stepsToFace(__m256 u, __m256 d, __m256i blk) {
  const __m256 zero = _mm256_setzero_ps();
  const __m256 lo = _mm256_cvtepi32_ps(_mm256_slli_epi32(blk, MacrocellGrid::kShift));
  const __m256 hi = _mm256_add_ps(lo, _mm256_set1_ps(static_cast<float>(MacrocellGrid::kSize)));
  const __m256 up = _mm256_div_ps(_mm256_sub_ps(hi, u), d), down = _mm256_div_ps(_mm256_sub_ps(u, lo), _mm256_sub_ps(zero, d));
  const __m256 gt = _mm256_cmp_ps(d, zero, _CMP_GT_OQ), lt = _mm256_cmp_ps(d, zero, _CMP_LT_OQ);
  return _mm256_blendv_ps(_mm256_blendv_ps(_mm256_set1_ps(1e9f), down, lt), up, gt);
}
// Compensated (Kahan) sum += term, per lane.
KILN_AVX2 void kahan8(__m256& sum, __m256& comp, __m256 term) {
  const __m256 y = _mm256_sub_ps(term, comp), t = _mm256_add_ps(sum, y);
  comp = _mm256_sub_ps(_mm256_sub_ps(t, sum), y);
  sum = t;
}
KILN_AVX2 __m256 lerp8(__m256 p, __m256 q, __m256 w) { return _mm256_fmadd_ps(w, _mm256_sub_ps(q, p), p); }
KILN_AVX2 __m256 gather8(const float* base, __m256i index, __m256 mask) {
  return _mm256_mask_i32gather_ps(_mm256_setzero_ps(), base, index, mask, 4);
}
// 1-byte cells at index and index + 1 from one 4-byte gather (never past the array).
KILN_AVX2 void cellPair(const PacketContext& c, __m256i index, __m256 mask, __m256& first, __m256& second) {
  const __m256i past = _mm256_max_epi32(_mm256_sub_epi32(index, _mm256_set1_epi32(c.lastReadable)), _mm256_setzero_si256());
  const __m256i word = _mm256_srlv_epi32(
      _mm256_mask_i32gather_epi32(_mm256_setzero_si256(), static_cast<const int*>(c.values), _mm256_sub_epi32(index, past),
                                  _mm256_castps_si256(mask), 1),
      _mm256_slli_epi32(past, 3));
  const __m256i byte = _mm256_set1_epi32(0xff);
  first = _mm256_cvtepi32_ps(_mm256_and_si256(word, byte));
  second = _mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srli_epi32(word, 8), byte));
}

// Returns a bit per lane that must be redone by the scalar loop.
template <bool Bytes, int Effect>
__attribute__((target("avx2,fma"))) unsigned marchPacket(const PacketContext& c, const PacketLane (&lanes)[8],
                                                         PremultipliedRgba (&out)[8], std::uint64_t& taken) {
  alignas(32) float u0[3][8], du[3][8], runStart[8];
  alignas(32) int steps[8], live[8];
  for (int l = 0; l < 8; ++l) {
    for (int a = 0; a < 3; ++a) u0[a][l] = lanes[l].u0[a], du[a][l] = lanes[l].du[a];
    runStart[l] = lanes[l].t0;
    steps[l] = lanes[l].active ? static_cast<int>(std::min<std::int64_t>(lanes[l].steps, 1 << 30)) : 0;
    live[l] = lanes[l].active ? -1 : 0;
  }
  const __m256 ux0 = _mm256_load_ps(u0[0]), uy0 = _mm256_load_ps(u0[1]), uz0 = _mm256_load_ps(u0[2]);
  const __m256 dux = _mm256_load_ps(du[0]), duy = _mm256_load_ps(du[1]), duz = _mm256_load_ps(du[2]);
  const __m256i len = _mm256_load_si256(reinterpret_cast<const __m256i*>(steps));
  __m256i j = _mm256_setzero_si256();
  __m256 r = _mm256_setzero_ps(), g = r, b = r, a = r;
  const __m256 one = _mm256_set1_ps(1.0f), stop = _mm256_set1_ps(c.stopAt), half = _mm256_set1_ps(0.5f);
  __m256 tr = one;  // transmittance, exact once a lane is past half opacity (see accumulate())
  __m256 cr = _mm256_setzero_ps(), cg = cr, cb = cr;  // Kahan compensation of the colour sums
  [[maybe_unused]] __m256 brightest = _mm256_set1_ps(-1.0f);  // maximum-intensity projection
  // Depth cueing's constants; the other instantiations never use them.
  [[maybe_unused]] const __m256 tStart = _mm256_load_ps(runStart), tStep = _mm256_set1_ps(c.step),
                                cue = _mm256_set1_ps(c.cue), cueNear = _mm256_set1_ps(c.cueNear),
                                cueScale = _mm256_set1_ps(c.cueScale);
  const __m256i sy = _mm256_set1_epi32(c.strideY), sz = _mm256_set1_epi32(c.strideZ);
  const __m256 scale = _mm256_set1_ps(c.scale), offset = _mm256_set1_ps(c.offset);
  const __m256 tableLast = _mm256_set1_ps(static_cast<float>(c.tableLast));
  __m256i redo = _mm256_setzero_si256();
  __m256i running = _mm256_load_si256(reinterpret_cast<const __m256i*>(live));
  std::uint64_t count = 0;
  for (;;) {
    // A lane runs while it has samples left, is not opaque and needs no redo.
    running = _mm256_and_si256(running, _mm256_cmpgt_epi32(len, j));
    running = _mm256_andnot_si256(_mm256_castps_si256(_mm256_cmp_ps(a, stop, _CMP_GE_OQ)), running);
    running = _mm256_andnot_si256(redo, running);
    if (_mm256_testz_si256(running, running)) break;
    const __m256 jf = _mm256_cvtepi32_ps(j);
    const __m256 ux = _mm256_fmadd_ps(jf, dux, ux0), uy = _mm256_fmadd_ps(jf, duy, uy0), uz = _mm256_fmadd_ps(jf, duz, uz0);
    const __m256 fx = _mm256_floor_ps(ux), fy = _mm256_floor_ps(uy), fz = _mm256_floor_ps(uz);
    const __m256i ix = _mm256_cvttps_epi32(fx), iy = _mm256_cvttps_epi32(fy), iz = _mm256_cvttps_epi32(fz);
    __m256i sampling = running;
    if (c.empty) {
      // The lane's block; empty ones are jumped over, lane by lane.
      const __m256i zero = _mm256_setzero_si256();
      const __m256i bx = blockOf(ix, c.blocks[0]), by = blockOf(iy, c.blocks[1]), bz = blockOf(iz, c.blocks[2]);
      const __m256i flat = _mm256_add_epi32(
          bx, _mm256_mullo_epi32(_mm256_set1_epi32(c.blocks[0]),
                                 _mm256_add_epi32(by, _mm256_mullo_epi32(_mm256_set1_epi32(c.blocks[1]), bz))));
      const __m256i flags = _mm256_and_si256(
          _mm256_mask_i32gather_epi32(zero, reinterpret_cast<const int*>(c.empty), _mm256_and_si256(flat, running), running, 1),
          _mm256_set1_epi32(0xff));
      const __m256i skipping = _mm256_and_si256(running, _mm256_cmpgt_epi32(flags, zero));
      if (!_mm256_testz_si256(skipping, skipping)) {
        // Samples that surely stay in the block: min over axes of (face - u) / du, less a margin.
        __m256 n = _mm256_min_ps(_mm256_min_ps(stepsToFace(ux, dux, bx), stepsToFace(uy, duy, by)), stepsToFace(uz, duz, bz));
        n = _mm256_max_ps(_mm256_ceil_ps(_mm256_sub_ps(_mm256_min_ps(n, _mm256_set1_ps(1e9f)), _mm256_set1_ps(1e-3f))), one);
        j = _mm256_add_epi32(j, _mm256_and_si256(skipping, _mm256_cvttps_epi32(n)));
        sampling = _mm256_andnot_si256(skipping, running);
        if (_mm256_testz_si256(sampling, sampling)) continue;
      }
    }
    // Trilinear from eight gathers (ghost cells make every index valid).
    const __m256 wx = _mm256_sub_ps(ux, fx), wy = _mm256_sub_ps(uy, fy), wz = _mm256_sub_ps(uz, fz);
    const __m256i base = _mm256_and_si256(
        sampling, _mm256_add_epi32(ix, _mm256_add_epi32(_mm256_mullo_epi32(iy, sy), _mm256_mullo_epi32(iz, sz))));
    const __m256 mask = _mm256_castsi256_ps(sampling), zerof = _mm256_setzero_ps();
    const __m256i o1 = _mm256_set1_epi32(1), oyz = _mm256_add_epi32(sy, sz);
    __m256 c000, c100, c010, c110, c001, c101, c011, c111;
    if constexpr (Bytes) {
      // A 4-byte gather brings both x-neighbours of a row: 4 gathers, not 8.
      cellPair(c, base, mask, c000, c100);
      cellPair(c, _mm256_add_epi32(base, sy), mask, c010, c110);
      cellPair(c, _mm256_add_epi32(base, sz), mask, c001, c101);
      cellPair(c, _mm256_add_epi32(base, oyz), mask, c011, c111);
    } else {
      const float* v = static_cast<const float*>(c.values);
      c000 = gather8(v, base, mask), c100 = gather8(v, _mm256_add_epi32(base, o1), mask);
      c010 = gather8(v, _mm256_add_epi32(base, sy), mask);
      c110 = gather8(v, _mm256_add_epi32(base, _mm256_add_epi32(sy, o1)), mask);
      c001 = gather8(v, _mm256_add_epi32(base, sz), mask);
      c101 = gather8(v, _mm256_add_epi32(base, _mm256_add_epi32(sz, o1)), mask);
      c011 = gather8(v, _mm256_add_epi32(base, oyz), mask);
      c111 = gather8(v, _mm256_add_epi32(base, _mm256_add_epi32(oyz, o1)), mask);
    }
    const __m256 value = lerp8(lerp8(lerp8(c000, c100, wx), lerp8(c010, c110, wx), wy),
                               lerp8(lerp8(c001, c101, wx), lerp8(c011, c111, wx), wy), wz);
    // Non-finite values go to the scalar loop (its careful path).
    const __m256 finite = _mm256_cmp_ps(_mm256_sub_ps(value, value), zerof, _CMP_EQ_OQ);
    redo = _mm256_or_si256(redo, _mm256_andnot_si256(_mm256_castps_si256(finite), sampling));
    sampling = _mm256_and_si256(sampling, _mm256_castps_si256(finite));
    // Classify: interpolate the premultiplied, step-corrected table.
    const __m256 pos = _mm256_min_ps(_mm256_max_ps(_mm256_fmadd_ps(value, scale, offset), zerof), tableLast);
    if constexpr (Effect == kPacketMaximumIntensity) {  // the brightest value, in [0, 1]
      const __m256 smaskMip = _mm256_castsi256_ps(sampling);
      brightest = _mm256_blendv_ps(brightest, _mm256_max_ps(brightest, _mm256_div_ps(pos, tableLast)), smaskMip);
      j = _mm256_sub_epi32(j, sampling);
      count += static_cast<std::uint64_t>(__builtin_popcount(static_cast<unsigned>(_mm256_movemask_ps(smaskMip))));
      continue;
    }
    const __m256i t0 = _mm256_and_si256(sampling, _mm256_cvttps_epi32(_mm256_add_ps(pos, _mm256_set1_ps(0.5f))));
    const __m256 smask = _mm256_castsi256_ps(sampling);
    const __m256i e0 = _mm256_slli_epi32(t0, 2);
    const __m256 sr = gather8(c.table, e0, smask), sg = gather8(c.table + 1, e0, smask);
    const __m256 sb = gather8(c.table + 2, e0, smask), sa = gather8(c.table + 3, e0, smask);
    const __m256 thick = _mm256_cmp_ps(a, half, _CMP_GE_OQ);
    __m256 transmit = _mm256_and_ps(smask, _mm256_blendv_ps(_mm256_sub_ps(one, a), tr, thick));
    const __m256 opacityWeight = transmit;
    if constexpr (Effect == kPacketDepthCue) {  // depth cueing fades colour, not opacity
      const __m256 t = _mm256_fmadd_ps(_mm256_cvtepi32_ps(j), tStep, tStart);
      const __m256 f = _mm256_min_ps(_mm256_max_ps(_mm256_mul_ps(_mm256_sub_ps(t, cueNear), cueScale), zerof), one);
      transmit = _mm256_mul_ps(transmit, _mm256_fnmadd_ps(cue, f, one));
    }
    kahan8(r, cr, _mm256_mul_ps(transmit, sr)), kahan8(g, cg, _mm256_mul_ps(transmit, sg));
    kahan8(b, cb, _mm256_mul_ps(transmit, sb));
    const __m256 thinA = _mm256_fmadd_ps(opacityWeight, sa, a);
    const __m256 thickT = _mm256_fnmadd_ps(_mm256_and_ps(smask, tr), sa, tr);
    tr = _mm256_blendv_ps(_mm256_sub_ps(one, thinA), thickT, thick);
    a = _mm256_blendv_ps(thinA, _mm256_sub_ps(one, thickT), thick);
    j = _mm256_sub_epi32(j, sampling);  // sampling lanes hold -1: one step on
    count += static_cast<std::uint64_t>(__builtin_popcount(static_cast<unsigned>(_mm256_movemask_ps(smask))));
  }
  alignas(32) float rr[8], gg[8], bb[8], aa[8];
  if constexpr (Effect == kPacketMaximumIntensity) {  // grey, premultiplied; nothing sampled: transparent
    _mm256_store_ps(aa, brightest);
    for (int l = 0; l < 8; ++l) {
      const float m = std::max(aa[l], 0.0f);
      out[l] = {m, m, m, m};
    }
    taken += count;
    return static_cast<unsigned>(_mm256_movemask_ps(_mm256_castsi256_ps(redo)));
  }
  _mm256_store_ps(rr, r), _mm256_store_ps(gg, g), _mm256_store_ps(bb, b), _mm256_store_ps(aa, a);
  for (int l = 0; l < 8; ++l) out[l] = {rr[l], gg[l], bb[l], aa[l]};
  taken += count;
  return static_cast<unsigned>(_mm256_movemask_ps(_mm256_castsi256_ps(redo)));
}
#undef KILN_AVX2

// The same march, sixteen rays at a time, for AVX-512 machines. (GCC 12's
// AVX-512 headers trip -Wmaybe-uninitialized on their own undefined vectors.)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#define KILN_AVX512 __attribute__((target("avx512f"), always_inline)) inline
KILN_AVX512 __m512i blockOf16(__m512i i, int n) {
  return _mm512_min_epi32(_mm512_max_epi32(_mm512_srai_epi32(i, MacrocellGrid::kShift), _mm512_setzero_si512()),
                          _mm512_set1_epi32(n - 1));
}
KILN_AVX512 __m512 stepsToFace16(__m512 u, __m512 d, __m512i blk) {
  const __m512 zero = _mm512_setzero_ps();
  const __m512 lo = _mm512_cvtepi32_ps(_mm512_slli_epi32(blk, MacrocellGrid::kShift));
  const __m512 hi = _mm512_add_ps(lo, _mm512_set1_ps(static_cast<float>(MacrocellGrid::kSize)));
  const __m512 up = _mm512_div_ps(_mm512_sub_ps(hi, u), d), down = _mm512_div_ps(_mm512_sub_ps(u, lo), _mm512_sub_ps(zero, d));
  const __mmask16 gt = _mm512_cmp_ps_mask(d, zero, _CMP_GT_OQ), lt = _mm512_cmp_ps_mask(d, zero, _CMP_LT_OQ);
  return _mm512_mask_blend_ps(gt, _mm512_mask_blend_ps(lt, _mm512_set1_ps(1e9f), down), up);
}
KILN_AVX512 void kahan16(__m512& sum, __m512& comp, __m512 term) {
  const __m512 y = _mm512_sub_ps(term, comp), t = _mm512_add_ps(sum, y);
  comp = _mm512_sub_ps(_mm512_sub_ps(t, sum), y);
  sum = t;
}
KILN_AVX512 __m512 lerp16(__m512 p, __m512 q, __m512 w) { return _mm512_fmadd_ps(w, _mm512_sub_ps(q, p), p); }
KILN_AVX512 __m512 gather16(const float* base, __m512i index, __mmask16 mask) {
  return _mm512_mask_i32gather_ps(_mm512_setzero_ps(), mask, index, base, 4);
}
KILN_AVX512 void cellPair16(const PacketContext& c, __m512i index, __mmask16 mask, __m512& first, __m512& second) {
  const __m512i past = _mm512_max_epi32(_mm512_sub_epi32(index, _mm512_set1_epi32(c.lastReadable)), _mm512_setzero_si512());
  const __m512i word = _mm512_srlv_epi32(
      _mm512_mask_i32gather_epi32(_mm512_setzero_si512(), mask, _mm512_sub_epi32(index, past), c.values, 1),
      _mm512_slli_epi32(past, 3));
  const __m512i byte = _mm512_set1_epi32(0xff);
  first = _mm512_cvtepi32_ps(_mm512_and_si512(word, byte));
  second = _mm512_cvtepi32_ps(_mm512_and_si512(_mm512_srli_epi32(word, 8), byte));
}

template <bool Bytes, int Effect>
__attribute__((target("avx512f"))) unsigned marchPacket16(const PacketContext& c, const PacketLane (&lanes)[16],
                                                          PremultipliedRgba (&out)[16], std::uint64_t& taken) {
  alignas(64) float u0[3][16], du[3][16], runStart[16];
  alignas(64) int steps[16];
  __mmask16 running = 0;
  for (int l = 0; l < 16; ++l) {
    for (int a = 0; a < 3; ++a) u0[a][l] = lanes[l].u0[a], du[a][l] = lanes[l].du[a];
    runStart[l] = lanes[l].t0;
    steps[l] = lanes[l].active ? static_cast<int>(std::min<std::int64_t>(lanes[l].steps, 1 << 30)) : 0;
    if (lanes[l].active) running = static_cast<__mmask16>(running | (1u << l));
  }
  const __m512 ux0 = _mm512_load_ps(u0[0]), uy0 = _mm512_load_ps(u0[1]), uz0 = _mm512_load_ps(u0[2]);
  const __m512 dux = _mm512_load_ps(du[0]), duy = _mm512_load_ps(du[1]), duz = _mm512_load_ps(du[2]);
  const __m512i len = _mm512_load_si512(steps);
  __m512i j = _mm512_setzero_si512();
  __m512 r = _mm512_setzero_ps(), g = r, b = r, a = r;
  const __m512 one = _mm512_set1_ps(1.0f), stop = _mm512_set1_ps(c.stopAt), zerof = _mm512_setzero_ps();
  const __m512 half = _mm512_set1_ps(0.5f);
  __m512 tr = one;  // transmittance, exact once a lane is past half opacity (see accumulate())
  __m512 cr = _mm512_setzero_ps(), cg = cr, cb = cr;  // Kahan compensation of the colour sums
  [[maybe_unused]] __m512 brightest = _mm512_set1_ps(-1.0f);  // maximum-intensity projection
  // Depth cueing's constants; the other instantiations never use them.
  [[maybe_unused]] const __m512 tStart = _mm512_load_ps(runStart), tStep = _mm512_set1_ps(c.step),
                                cue = _mm512_set1_ps(c.cue), cueNear = _mm512_set1_ps(c.cueNear),
                                cueScale = _mm512_set1_ps(c.cueScale);
  const __m512i sy = _mm512_set1_epi32(c.strideY), sz = _mm512_set1_epi32(c.strideZ), o1 = _mm512_set1_epi32(1);
  const __m512i oyz = _mm512_add_epi32(sy, sz);
  const __m512 scale = _mm512_set1_ps(c.scale), offset = _mm512_set1_ps(c.offset);
  const __m512 tableLast = _mm512_set1_ps(static_cast<float>(c.tableLast));
  __mmask16 redo = 0;
  std::uint64_t count = 0;
  for (;;) {
    running = static_cast<__mmask16>(running & _mm512_cmpgt_epi32_mask(len, j) & ~_mm512_cmp_ps_mask(a, stop, _CMP_GE_OQ) & ~redo);
    if (running == 0) break;
    const __m512 jf = _mm512_cvtepi32_ps(j);
    const __m512 ux = _mm512_fmadd_ps(jf, dux, ux0), uy = _mm512_fmadd_ps(jf, duy, uy0), uz = _mm512_fmadd_ps(jf, duz, uz0);
    const __m512 fx = _mm512_roundscale_ps(ux, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
    const __m512 fy = _mm512_roundscale_ps(uy, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
    const __m512 fz = _mm512_roundscale_ps(uz, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
    const __m512i ix = _mm512_cvttps_epi32(fx), iy = _mm512_cvttps_epi32(fy), iz = _mm512_cvttps_epi32(fz);
    __mmask16 sampling = running;
    if (c.empty) {
      const __m512i bx = blockOf16(ix, c.blocks[0]), by = blockOf16(iy, c.blocks[1]), bz = blockOf16(iz, c.blocks[2]);
      const __m512i flat = _mm512_add_epi32(
          bx, _mm512_mullo_epi32(_mm512_set1_epi32(c.blocks[0]),
                                 _mm512_add_epi32(by, _mm512_mullo_epi32(_mm512_set1_epi32(c.blocks[1]), bz))));
      const __m512i flags = _mm512_and_si512(
          _mm512_mask_i32gather_epi32(_mm512_setzero_si512(), running, flat, c.empty, 1), _mm512_set1_epi32(0xff));
      const __mmask16 skipping = static_cast<__mmask16>(running & _mm512_cmpgt_epi32_mask(flags, _mm512_setzero_si512()));
      if (skipping) {
        __m512 n = _mm512_min_ps(_mm512_min_ps(stepsToFace16(ux, dux, bx), stepsToFace16(uy, duy, by)), stepsToFace16(uz, duz, bz));
        n = _mm512_max_ps(_mm512_roundscale_ps(_mm512_sub_ps(_mm512_min_ps(n, _mm512_set1_ps(1e9f)), _mm512_set1_ps(1e-3f)),
                                               _MM_FROUND_TO_POS_INF | _MM_FROUND_NO_EXC),
                          one);
        j = _mm512_mask_add_epi32(j, skipping, j, _mm512_cvttps_epi32(n));
        sampling = static_cast<__mmask16>(running & ~skipping);
        if (sampling == 0) continue;
      }
    }
    const __m512 wx = _mm512_sub_ps(ux, fx), wy = _mm512_sub_ps(uy, fy), wz = _mm512_sub_ps(uz, fz);
    const __m512i base = _mm512_maskz_add_epi32(
        sampling, ix, _mm512_add_epi32(_mm512_mullo_epi32(iy, sy), _mm512_mullo_epi32(iz, sz)));
    __m512 c000, c100, c010, c110, c001, c101, c011, c111;
    if constexpr (Bytes) {
      cellPair16(c, base, sampling, c000, c100);
      cellPair16(c, _mm512_add_epi32(base, sy), sampling, c010, c110);
      cellPair16(c, _mm512_add_epi32(base, sz), sampling, c001, c101);
      cellPair16(c, _mm512_add_epi32(base, oyz), sampling, c011, c111);
    } else {
      const float* v = static_cast<const float*>(c.values);
      c000 = gather16(v, base, sampling), c100 = gather16(v, _mm512_add_epi32(base, o1), sampling);
      c010 = gather16(v, _mm512_add_epi32(base, sy), sampling);
      c110 = gather16(v, _mm512_add_epi32(base, _mm512_add_epi32(sy, o1)), sampling);
      c001 = gather16(v, _mm512_add_epi32(base, sz), sampling);
      c101 = gather16(v, _mm512_add_epi32(base, _mm512_add_epi32(sz, o1)), sampling);
      c011 = gather16(v, _mm512_add_epi32(base, oyz), sampling);
      c111 = gather16(v, _mm512_add_epi32(base, _mm512_add_epi32(oyz, o1)), sampling);
    }
    const __m512 value = lerp16(lerp16(lerp16(c000, c100, wx), lerp16(c010, c110, wx), wy),
                                lerp16(lerp16(c001, c101, wx), lerp16(c011, c111, wx), wy), wz);
    const __mmask16 finite = _mm512_cmp_ps_mask(_mm512_sub_ps(value, value), zerof, _CMP_EQ_OQ);
    redo = static_cast<__mmask16>(redo | (sampling & ~finite));
    sampling = static_cast<__mmask16>(sampling & finite);
    const __m512 pos = _mm512_min_ps(_mm512_max_ps(_mm512_fmadd_ps(value, scale, offset), zerof), tableLast);
    if constexpr (Effect == kPacketMaximumIntensity) {  // the brightest value, in [0, 1]
      brightest = _mm512_mask_max_ps(brightest, sampling, brightest, _mm512_div_ps(pos, tableLast));
      j = _mm512_mask_add_epi32(j, sampling, j, o1);
      count += static_cast<std::uint64_t>(__builtin_popcount(static_cast<unsigned>(sampling)));
      continue;
    }
    const __m512i e0 = _mm512_slli_epi32(
        _mm512_maskz_cvttps_epi32(sampling, _mm512_add_ps(pos, _mm512_set1_ps(0.5f))), 2);
    const __m512 sr = gather16(c.table, e0, sampling), sg = gather16(c.table + 1, e0, sampling);
    const __m512 sb = gather16(c.table + 2, e0, sampling), sa = gather16(c.table + 3, e0, sampling);
    const __mmask16 thick = _mm512_cmp_ps_mask(a, half, _CMP_GE_OQ);
    const __m512 opacityWeight = _mm512_maskz_mov_ps(sampling, _mm512_mask_blend_ps(thick, _mm512_sub_ps(one, a), tr));
    __m512 transmit = opacityWeight;
    if constexpr (Effect == kPacketDepthCue) {  // depth cueing fades colour, not opacity
      const __m512 t = _mm512_fmadd_ps(_mm512_cvtepi32_ps(j), tStep, tStart);
      const __m512 f = _mm512_min_ps(_mm512_max_ps(_mm512_mul_ps(_mm512_sub_ps(t, cueNear), cueScale), zerof), one);
      transmit = _mm512_mul_ps(transmit, _mm512_fnmadd_ps(cue, f, one));
    }
    kahan16(r, cr, _mm512_mul_ps(transmit, sr)), kahan16(g, cg, _mm512_mul_ps(transmit, sg));
    kahan16(b, cb, _mm512_mul_ps(transmit, sb));
    const __m512 thinA = _mm512_fmadd_ps(opacityWeight, sa, a);
    const __m512 thickT = _mm512_fnmadd_ps(_mm512_maskz_mov_ps(sampling, tr), sa, tr);
    tr = _mm512_mask_blend_ps(thick, _mm512_sub_ps(one, thinA), thickT);
    a = _mm512_mask_blend_ps(thick, thinA, _mm512_sub_ps(one, thickT));
    j = _mm512_mask_add_epi32(j, sampling, j, o1);
    count += static_cast<std::uint64_t>(__builtin_popcount(static_cast<unsigned>(sampling)));
  }
  alignas(64) float rr[16], gg[16], bb[16], aa[16];
  if constexpr (Effect == kPacketMaximumIntensity) {  // grey, premultiplied; nothing sampled: transparent
    _mm512_store_ps(aa, brightest);
    for (int l = 0; l < 16; ++l) {
      const float m = std::max(aa[l], 0.0f);
      out[l] = {m, m, m, m};
    }
    taken += count;
    return redo;
  }
  _mm512_store_ps(rr, r), _mm512_store_ps(gg, g), _mm512_store_ps(bb, b), _mm512_store_ps(aa, a);
  for (int l = 0; l < 16; ++l) out[l] = {rr[l], gg[l], bb[l], aa[l]};
  taken += count;
  return redo;
}
#undef KILN_AVX512
#pragma GCC diagnostic pop
#endif

class RaycastRenderer final : public Renderer {
 public:
  std::string_view name() const override { return KILN_RAYCAST_NAME; }

 protected:
  void renderInto(const RenderRequest& request, PartialPlane& partial) const override {
    const Brick& brick = request.brick;
    // Without opacity correction each sample uses the table alpha as is.
    const double exponent =
        request.view.opacityCorrection ? request.view.step / request.view.opacityUnitLength : 1.0;
    const Reconstruction mode = request.view.reconstruction;
    std::visit(
        [&](const auto& cells) {
          using T = std::decay_t<decltype(cells)>;
          if constexpr (std::is_same_v<T, ScaledByteCells>) {
            CorrectedTable table;
            for (const StraightRgba& c : *cells.colorTable) table.add(c, exponent);
            castRays(request, ScalarClassifier<std::uint8_t>(cells.values, brick, 0.0f, 255.0f, table.refined(8), mode),
                     partial);
          } else if constexpr (std::is_same_v<T, Float32Cells>) {
            // 1024 exact evaluations (expm1/log1p each), refined 8x by interpolation:
            // a render call of a small brick must not pay for 8192 of them.
            constexpr int kEntries = 1024;
            CorrectedTable table;
            for (int i = 0; i < kEntries; ++i)
              table.add(cells.transfer->evaluate(static_cast<float>(i) / (kEntries - 1)), exponent);
            castRays(request,
                     ScalarClassifier<float>(cells.values, brick, cells.valueMin, cells.valueMax, table.refined(8), mode),
                     partial);
          } else if constexpr (std::is_same_v<T, Rgb8Cells>) {
            castRays(request, ColorClassifier<3>(cells.values, brick, cells.opacity, exponent, mode), partial);
          } else {
            castRays(request, ColorClassifier<4>(cells.values, brick, 0.0f, exponent, mode), partial);
          }
        },
        brick.cells);
  }

 private:
  template <class Classifier>
  static void castRays(const RenderRequest& request, const Classifier& classify, PartialPlane& partial) {
    const View& view = request.view;
    const CameraRays rays(view);
    const Box3 owned = intersect(partial.brickBox, view.clipBox);
    const PixelRect rect = partial.rect;
    const int threads = request.threads > 0 ? request.threads : omp_get_max_threads();
    const float stopAt = static_cast<float>(view.earlyTermination);
    const MacrocellGrid* empty = classify.macrocells();

    // A ray's plan: its runs of owned, unclipped lattice samples (at most
    // two; a shell can cut a ray in two) and its start in local coordinates.
    struct Plan {
      int pieces = 0;
      std::int64_t kA[2], kB[2];
      float u0[2][3], du[3];
      Vec3 origin, direction;  // for effects that need world positions and the view direction
    };
    const auto planRay = [&](int x, int y, Plan& plan) {
      plan.pieces = 0;
      const Ray ray = rays.throughPixel(x, y);
      plan.origin = ray.origin, plan.direction = ray.direction;
      double tEnter, tExit;
      if (!intersect(ray, owned, tEnter, tExit)) return;
      // Which lattice samples t = k * step this brick owns: the exact
      // half-open test on the bit-identical position, at both ends of the
      // range (a straight ray meets a box in one contiguous run of k).
      const auto owns = [&](std::int64_t k) {
        return owned.contains(ray.origin + (static_cast<double>(k) * view.step) * ray.direction);
      };
      auto kFirst = static_cast<std::int64_t>(std::ceil(tEnter / view.step)) - 1;
      auto kLast = static_cast<std::int64_t>(std::floor(tExit / view.step)) + 1;
      while (kFirst <= kLast && !owns(kFirst)) ++kFirst;
      while (kLast >= kFirst && !owns(kLast)) --kLast;
      if (kFirst > kLast) return;
      double c0[2], c1[2];
      const int pieces = clipIntervals(ray, view, request.layer, c0, c1);
      double stepLocal[3];
      classify.sampler().localStep(ray.direction, view.step, stepLocal);
      for (int a = 0; a < 3; ++a) plan.du[a] = static_cast<float>(stepLocal[a]);
      for (int piece = 0; piece < pieces; ++piece) {
        std::int64_t kA, kB;
        if (!latticeRange(c0[piece], c1[piece], view.step, kA, kB)) continue;
        kA = std::max(kA, kFirst), kB = std::min(kB, kLast);
        if (kA > kB) continue;
        // Inside a run, rays step through local coordinates (float is plenty:
        // positions drift by ~1e-5 cells over a thousand steps, and ownership
        // and clipping were settled here in double).
        double start[3];
        classify.sampler().toLocal(ray.origin + (static_cast<double>(kA) * view.step) * ray.direction, start);
        const int n = plan.pieces++;
        plan.kA[n] = kA, plan.kB[n] = kB;
        for (int a = 0; a < 3; ++a) plan.u0[n][a] = static_cast<float>(start[a]);
      }
    };
    // Optional effects (shading, depth cue, maximum intensity, clip-plane
    // highlight) live only in the WithEffects instantiation of the march: a
    // view asking for none runs the plain loop (or the packets) and pays nothing.
    const Effects& fx = view.effects;
    constexpr bool scalarCells = requires(const Classifier& c, const float (&u)[3]) { c.value(u); };
    // Normalized once per render, not per sample.
    const Vec3 fixedLight = fx.headlight || length(fx.lightDirection) == 0 ? Vec3{0, 0, 1} : normalize(fx.lightDirection);
    std::vector<Vec3> planeNormals;
    for (const HalfSpace& h : view.halfSpaces) planeNormals.push_back(normalize(h.normal));
    const auto effectSample = [&](const float (&u)[3], const Plan& plan, std::int64_t k, PremultipliedRgba& sample) {
      const double t = static_cast<double>(k) * view.step;
      if constexpr (scalarCells) {
        if (fx.shading && sample.a > 0) {
          // Central differences of the reconstructed field, in world units.
          Vec3 g;
          for (int a = 0; a < 3; ++a) {
            float lo[3] = {u[0], u[1], u[2]}, hi[3] = {u[0], u[1], u[2]};
            lo[a] -= 0.5f, hi[a] += 0.5f;
            g[a] = (classify.value(hi) - classify.value(lo)) * classify.sampler().cellScale(a);
          }
          const double norm = length(g);
          if (norm > 0 && std::isfinite(norm)) {
            // The normal points down the gradient (out of dense material). A
            // headlight lights both sides (no dark back faces); a fixed light
            // only the side facing it.
            const Vec3 n = (-1.0 / norm) * g, toEye = -1.0 * plan.direction;
            const Vec3 light = fx.headlight ? toEye : fixedLight;
            const Vec3 half = normalize(light + toEye);
            const double facing = fx.headlight ? std::abs(dot(n, light)) : std::max(0.0, dot(n, light));
            const double glint = fx.headlight ? std::abs(dot(n, half)) : std::max(0.0, dot(n, half));
            const auto lit = static_cast<float>(fx.ambient + fx.diffuse * facing);
            const auto shine = static_cast<float>(fx.specular * std::pow(glint, fx.shininess)) * sample.a;
            sample = {std::min(sample.a, sample.r * lit + shine), std::min(sample.a, sample.g * lit + shine),
                      std::min(sample.a, sample.b * lit + shine), sample.a};
          }
        }
      }
      if (fx.depthCue > 0) {
        const auto fade = static_cast<float>(
            1.0 - fx.depthCue * std::clamp((t - fx.cueNear) / (fx.cueFar - fx.cueNear), 0.0, 1.0));
        sample.r *= fade, sample.g *= fade, sample.b *= fade;
      }
      if (fx.highlightWidth > 0 && sample.a > 0) {
        const Vec3 p = plan.origin + t * plan.direction;
        for (std::size_t i = 0; i < planeNormals.size(); ++i)
          if (std::abs(dot(planeNormals[i], p - view.halfSpaces[i].point)) < fx.highlightWidth) {
            // The cut surface in the highlight's colour, at the material's opacity.
            const float scale = fx.highlight.a > 0 ? sample.a / fx.highlight.a : 0.0f;
            sample = {fx.highlight.r * scale, fx.highlight.g * scale, fx.highlight.b * scale, sample.a};
            break;
          }
      }
    };
    const auto marchScalar = [&]<bool WithEffects>(const Plan& plan, std::uint64_t& taken) {
      PremultipliedRgba acc;
      float transmittance = 1;
      Compensation compensation;
      float brightest = -1;  // maximum-intensity projection
      const bool mip = WithEffects && scalarCells && fx.maximumIntensity;
      const float(&du)[3] = plan.du;
      for (int piece = 0; piece < plan.pieces && acc.a < stopAt; ++piece) {
        const std::int64_t kA = plan.kA[piece], kB = plan.kB[piece];
        const float(&u0)[3] = plan.u0[piece];
        float u[3];
        std::int64_t block[3];
        std::int64_t recheck = kA;  // blocks are looked up only when the ray may have left one
        for (std::int64_t k = kA; k <= kB;) {
          const auto i = static_cast<float>(k - kA);
          u[0] = u0[0] + i * du[0], u[1] = u0[1] + i * du[1], u[2] = u0[2] + i * du[2];
          if (empty && !mip && k >= recheck) {
            const bool skip = empty->emptyAt(u, block);
            const std::int64_t inside = empty->stepsInside(u, du, block);
            if (skip) {
              k += inside;
              continue;
            }
            recheck = k + inside;
          }
          ++k;
          ++taken;
          PremultipliedRgba sample;
          if constexpr (WithEffects && scalarCells) {
            if (mip) {
              const float v = classify.value(u);
              if (!std::isnan(v)) brightest = std::max(brightest, classify.normalized(v));
              continue;
            }
          }
          if (!classify(u, sample)) continue;  // missing data is transparent
          if constexpr (WithEffects) effectSample(u, plan, k - 1, sample);
          accumulate(acc, transmittance, compensation, sample);
          if (acc.a >= stopAt) break;
        }
      }
      if (mip) return brightest < 0 ? PremultipliedRgba{} : PremultipliedRgba{brightest, brightest, brightest, brightest};
      return acc;
    };
#if KILN_RAYCAST_EFFECTS
    const bool withEffects = fx.any();
    // Maximum intensity replaces compositing (the other effects do not apply
    // to it); it and depth cueing run in the packets, shading and the
    // highlight need the scalar loop.
    const bool scalarEffects = !fx.maximumIntensity && (fx.shading || fx.highlightWidth > 0);
    const int packetEffect = fx.maximumIntensity ? kPacketMaximumIntensity
                             : fx.depthCue > 0   ? kPacketDepthCue
                                                 : kPacketPlain;
#else
    constexpr bool scalarEffects = false;
    constexpr int packetEffect = kPacketPlain;
    constexpr bool withEffects = false;  // the comparison build: no optional effect compiled in
#endif
    const auto march = [&](const Plan& plan, std::uint64_t& taken) {
      if (withEffects) return marchScalar.template operator()<KILN_RAYCAST_EFFECTS != 0>(plan, taken);
      return marchScalar.template operator()<false>(plan, taken);
    };

    // Scalar cells (float or 1-byte) with ghosts go eight rays at a time on AVX2 machines.
    constexpr bool bytes = std::is_same_v<Classifier, ScalarClassifier<std::uint8_t>>;
    bool packets = false;
    PacketContext context{};
    if constexpr (std::is_same_v<Classifier, ScalarClassifier<float>> || bytes) {
      const auto& sampler = classify.sampler();
      packets = request.packets && !scalarEffects && classify.mode() == Reconstruction::Trilinear && cpuHasAvx2() &&
                request.brick.ghostWidth >= 1 && sampler.cells() < (std::int64_t{1} << 31) &&
                classify.table().size() < (1u << 28);
      if (packets) {
        context.values = sampler.values();
        context.lastReadable = static_cast<int>(sampler.cells() - 4);
        context.strideY = static_cast<int>(sampler.strideY());
        context.strideZ = static_cast<int>(sampler.strideZ());
        context.table = classify.table().data();
        context.tableLast = static_cast<int>(classify.table().size() - 1);
        context.scale = classify.scale();
        context.offset = classify.offset();
        // Maximum intensity ignores the classification, so blocks it calls empty are not.
        context.empty = empty && !(withEffects && fx.maximumIntensity) ? empty->flags() : nullptr;
        for (int a = 0; a < 3; ++a) context.blocks[a] = empty ? static_cast<int>(empty->counts()[a]) : 1;
        context.stopAt = stopAt;
        if (withEffects && fx.depthCue > 0) {
          context.cue = fx.depthCue;
          context.cueNear = static_cast<float>(fx.cueNear);
          context.cueScale = static_cast<float>(1.0 / (fx.cueFar - fx.cueNear));
          context.step = static_cast<float>(view.step);
        }
      }
    }

    const int width = packets && cpuHasAvx512() ? 16 : 8;
    std::uint64_t taken = 0;
#pragma omp parallel for num_threads(threads) schedule(dynamic, 1) reduction(+ : taken)
    for (int y = rect.y0; y < rect.y1; ++y) {
      Plan plan[16];
      for (int x0 = rect.x0; x0 < rect.x1; x0 += packets ? width : 1) {
        if (!packets) {
          planRay(x0, y, plan[0]);
          partial.at(x0, y) = march(plan[0], taken);
          continue;
        }
#if defined(__x86_64__) || defined(__i386__)
        PacketLane lanes[16];
        unsigned scalar = 0;
        for (int l = 0; l < width && x0 + l < rect.x1; ++l) {
          planRay(x0 + l, y, plan[l]);
          if (plan[l].pieces == 1) {
            lanes[l] = {true, plan[l].kB[0] - plan[l].kA[0] + 1, {plan[l].u0[0][0], plan[l].u0[0][1], plan[l].u0[0][2]},
                        {plan[l].du[0], plan[l].du[1], plan[l].du[2]},
                        static_cast<float>(static_cast<double>(plan[l].kA[0]) * view.step)};
          } else if (plan[l].pieces == 2) {
            scalar |= 1u << l;
          }
        }
        PremultipliedRgba out[16];
        // Depth cueing and maximum intensity are instantiations of their own:
        // the plain view's kernel has none of either.
        auto& lanes8 = reinterpret_cast<const PacketLane(&)[8]>(lanes);
        auto& out8 = reinterpret_cast<PremultipliedRgba(&)[8]>(out);
        if (width == 16) {
          scalar |= packetEffect == kPacketMaximumIntensity ? marchPacket16<bytes, kPacketMaximumIntensity>(context, lanes, out, taken)
                    : packetEffect == kPacketDepthCue       ? marchPacket16<bytes, kPacketDepthCue>(context, lanes, out, taken)
                                                            : marchPacket16<bytes, kPacketPlain>(context, lanes, out, taken);
        } else {
          scalar |= packetEffect == kPacketMaximumIntensity ? marchPacket<bytes, kPacketMaximumIntensity>(context, lanes8, out8, taken)
                    : packetEffect == kPacketDepthCue       ? marchPacket<bytes, kPacketDepthCue>(context, lanes8, out8, taken)
                                                            : marchPacket<bytes, kPacketPlain>(context, lanes8, out8, taken);
        }
        for (int l = 0; l < width && x0 + l < rect.x1; ++l) {
          if (scalar & (1u << l)) out[l] = march(plan[l], taken);
          if (plan[l].pieces > 0) partial.at(x0 + l, y) = out[l];
        }
#endif
      }
    }
    if (request.stats) request.stats->samplesTaken += taken;
  }
};

}  // namespace

// The library's plugin is built with effects; bench_effects builds this file
// again without them (KILN_RAYCAST_EFFECTS=0) as "raycast-plain" to show the
// plain view pays nothing for them.
void KILN_RAYCAST_REGISTER() {
  registerRenderer(KILN_RAYCAST_NAME, [] { return std::make_unique<RaycastRenderer>(); });
}

}  // namespace kiln::render
