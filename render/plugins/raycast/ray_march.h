// SPDX-License-Identifier: Apache-2.0
// One ray at a time: its plan (the lattice runs this brick takes, in local
// cell coordinates), the optional per-sample effects, and the scalar march
// that is the reference for the packet kernels and runs whatever they do not.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "kiln/core/camera_rays.h"
#include "kiln/core/view.h"
#include "kiln/render/sample_lattice.h"
#include "plugins/raycast/accumulation.h"
#include "plugins/raycast/macrocells.h"
#include "plugins/raycast/step_levels.h"

namespace kiln::render::raycast {

// A ray's runs of owned, unclipped lattice samples (at most two; a shell can
// cut a ray in two), each with its first sample in local coordinates.
struct RayPlan {
  int pieces = 0;
  std::int64_t kA[2] = {0, 0}, kB[2] = {0, 0};
  float u0[2][3] = {}, du[3] = {};
  Vec3 origin, direction;  // for effects that need world positions and the view direction
};

// Ownership and clipping are settled here in double (sample_lattice.h);
// inside a run rays step through local coordinates in float (positions
// drift by ~1e-5 cells over a thousand steps).
template <class Sampler>
void planRay(const Ray& ray, const SampleRuns& runs, const View& view, const Sampler& sampler, RayPlan& plan) {
  plan.pieces = 0;
  plan.origin = ray.origin, plan.direction = ray.direction;
  if (runs.count == 0) return;
  double stepLocal[3];
  sampler.localStep(ray.direction, view.step, stepLocal);
  for (int a = 0; a < 3; ++a) plan.du[a] = static_cast<float>(stepLocal[a]);
  for (int i = 0; i < runs.count; ++i) {
    double start[3];
    sampler.toLocal(ray.origin + (static_cast<double>(runs.first[i]) * view.step) * ray.direction, start);
    plan.kA[i] = runs.first[i], plan.kB[i] = runs.last[i];
    for (int a = 0; a < 3; ++a) plan.u0[i][a] = static_cast<float>(start[a]);
  }
  plan.pieces = runs.count;
}
template <class Sampler>
void planRay(const Ray& ray, OwnedRange owned, const View& view, std::uint32_t layer, const Sampler& sampler,
             RayPlan& plan) {
  planRay(ray, layerSampleRuns(ray, view, layer, owned), view, sampler, plan);
}

// The per-sample effects of the scalar march: gradient shading, depth
// cueing, clip-plane highlight. Set up once per render.
template <class Classifier>
class EffectShader {
 public:
  static constexpr bool kScalarCells = requires(const Classifier& c, const float (&u)[3]) { c.value(u); };

  EffectShader(const View& view, const Classifier& classify) : view_(view), fx_(view.effects), classify_(classify) {
    fixedLight_ = fx_.headlight || length(fx_.lightDirection) == 0 ? Vec3{0, 0, 1} : normalize(fx_.lightDirection);
    for (const HalfSpace& h : view.halfSpaces) planeNormals_.push_back(normalize(h.normal));
  }

  void apply(const float (&u)[3], const RayPlan& plan, std::int64_t k, PremultipliedRgba& sample) const {
    const double t = static_cast<double>(k) * view_.step;
    if constexpr (kScalarCells) {
      if (fx_.shading && sample.a > 0) shade(u, plan, sample);
    }
    if (fx_.depthCue > 0) {
      const auto fade = static_cast<float>(
          1.0 - fx_.depthCue * std::clamp((t - fx_.cueNear) / (fx_.cueFar - fx_.cueNear), 0.0, 1.0));
      sample.r *= fade, sample.g *= fade, sample.b *= fade;
    }
    if (fx_.highlightWidth > 0 && sample.a > 0) {
      const Vec3 p = plan.origin + t * plan.direction;
      for (std::size_t i = 0; i < planeNormals_.size(); ++i)
        if (std::abs(dot(planeNormals_[i], p - view_.halfSpaces[i].point)) < fx_.highlightWidth) {
          // The cut surface in the highlight's colour, at the material's opacity.
          const float scale = fx_.highlight.a > 0 ? sample.a / fx_.highlight.a : 0.0f;
          sample = {fx_.highlight.r * scale, fx_.highlight.g * scale, fx_.highlight.b * scale, sample.a};
          break;
        }
    }
  }

 private:
  // Blinn-Phong on central differences of the reconstructed field, in world units.
  void shade(const float (&u)[3], const RayPlan& plan, PremultipliedRgba& sample) const {
    Vec3 g;
    for (int a = 0; a < 3; ++a) {
      float lo[3] = {u[0], u[1], u[2]}, hi[3] = {u[0], u[1], u[2]};
      lo[a] -= 0.5f, hi[a] += 0.5f;
      g[a] = (classify_.value(hi) - classify_.value(lo)) * classify_.sampler().cellScale(a);
    }
    const double norm = length(g);
    if (!(norm > 0) || !std::isfinite(norm)) return;
    // The normal points down the gradient (out of dense material). A
    // headlight lights both sides (no dark back faces); a fixed light only
    // the side facing it.
    const Vec3 n = (-1.0 / norm) * g, toEye = -1.0 * plan.direction;
    const Vec3 light = fx_.headlight ? toEye : fixedLight_;
    const Vec3 half = normalize(light + toEye);
    const double facing = fx_.headlight ? std::abs(dot(n, light)) : std::max(0.0, dot(n, light));
    const double glint = fx_.headlight ? std::abs(dot(n, half)) : std::max(0.0, dot(n, half));
    const auto lit = static_cast<float>(fx_.ambient + fx_.diffuse * facing);
    const auto shine = static_cast<float>(fx_.specular * std::pow(glint, fx_.shininess)) * sample.a;
    sample = {std::min(sample.a, sample.r * lit + shine), std::min(sample.a, sample.g * lit + shine),
              std::min(sample.a, sample.b * lit + shine), sample.a};
  }

  const View& view_;
  const Effects& fx_;
  const Classifier& classify_;
  Vec3 fixedLight_;
  std::vector<Vec3> planeNormals_;
};

// A ray that reached the view's early-termination opacity is opaque: so its
// alpha does not depend on where brick faces cut it (finish snaps composites
// the same way); its colour stays what it gathered, within 1 - threshold of
// the full integral.
inline PremultipliedRgba terminated(PremultipliedRgba acc, float stopAt) {
  if (acc.a >= stopAt) acc.a = 1.0f;
  return acc;
}

// The scalar march of one planned ray: empty blocks skipped, samples
// classified and accumulated front to back until the ray is opaque enough;
// with an error budget, each sample stands for the step its block's level
// allows (budgetStep) and is classified for that step's length.
// WithEffects instantiates the optional effects (maximum intensity included);
// the plain instantiation has none of them.
template <bool WithEffects, class Classifier>
PremultipliedRgba marchScalar(const RayPlan& plan, const Classifier& classify, const MacrocellGrid* empty,
                              float stopAt, const EffectShader<Classifier>& shader, bool maximumIntensity,
                              std::uint64_t& taken) {
  constexpr bool kScalarCells = EffectShader<Classifier>::kScalarCells;
  PremultipliedRgba acc;
  float transmittance = 1;
  Compensation compensation;
  float brightest = -1;  // maximum-intensity projection
  const bool mip = WithEffects && kScalarCells && maximumIntensity;
  bool budgeted = false;
  if constexpr (requires { classify.stepTables(); }) budgeted = classify.stepTables() && empty && !mip;
  const float(&du)[3] = plan.du;
  for (int piece = 0; piece < plan.pieces && acc.a < stopAt; ++piece) {
    const std::int64_t kA = plan.kA[piece], kB = plan.kB[piece];
    const float(&u0)[3] = plan.u0[piece];
    float u[3];
    std::int64_t block[3];
    std::int64_t recheck = kA;  // blocks are looked up only when the ray may have left one
    int level = 0;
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
        level = empty->levelOf(block);
      }
      std::int64_t sampleK = k;
      int stepLevel = 0;
      (void)stepLevel;  // classifiers without step tables
      if (budgeted) {
        const std::int64_t samples = budgetStep(k, level, kB - k + 1);
        stepLevel = std::countr_zero(static_cast<std::uint64_t>(samples));
        sampleK = budgetSamplePosition(k, samples);
        const auto m = static_cast<float>(sampleK - kA);
        u[0] = u0[0] + m * du[0], u[1] = u0[1] + m * du[1], u[2] = u0[2] + m * du[2];
        k += samples;
      } else {
        ++k;
      }
      ++taken;
      PremultipliedRgba sample;
      if constexpr (WithEffects && kScalarCells) {
        if (mip) {
          const float v = classify.value(u);
          if (!std::isnan(v)) brightest = std::max(brightest, classify.normalized(v));
          continue;
        }
      }
      if constexpr (requires { classify.stepTables(); }) {
        if (budgeted) {
          const float v = classify.value(u);
          if (std::isnan(v)) continue;  // missing data is transparent
          sample = classify.classifyAtLevel(v, stepLevel);
        } else if (!classify(u, sample)) {
          continue;
        }
      } else if (!classify(u, sample)) {
        continue;
      }
      if constexpr (WithEffects) shader.apply(u, plan, sampleK, sample);
      accumulate(acc, transmittance, compensation, sample);
      if (acc.a >= stopAt) break;
    }
  }
  if (mip) return brightest < 0 ? PremultipliedRgba{} : PremultipliedRgba{brightest, brightest, brightest, brightest};
  return terminated(acc, stopAt);
}

// The pre-integrated march of one ray's runs: step k covers [k, k + 1) of
// the lattice and takes the segment table's entry for the values at its two
// ends (the one at k + 1 of a run's last step read past the run, from the
// ghost cells or clamped at the array's edge), so every brick takes exactly
// the steps of its own samples. `positionAt(piece, k, u)` gives sample k's
// local position. A step with both ends in one empty block, or in empty
// blocks of one transparent run of the transfer function, is skipped (the
// table is exactly zero there: ScalarClassifier); a missing (NaN) end makes
// the step transparent.
template <bool WithEffects, class Classifier, class PositionAt>
PremultipliedRgba marchSegments(const SampleRuns& runs, const PositionAt& positionAt, const RayPlan& plan,
                                const Classifier& classify, const MacrocellGrid* empty, float stopAt,
                                const EffectShader<Classifier>& shader, std::uint64_t& taken) {
  PremultipliedRgba acc;
  float transmittance = 1;
  Compensation compensation;
  for (int piece = 0; piece < runs.count && acc.a < stopAt; ++piece) {
    float front[3], back[3], frontValue = 0;
    bool haveFront = false;
    positionAt(piece, runs.first[piece], front);
    for (std::int64_t k = runs.first[piece]; k <= runs.last[piece]; ++k) {
      positionAt(piece, k + 1, back);
      std::int64_t blockF[3], blockB[3];
      const std::uint8_t flagsF = empty ? empty->flagsAt(front, blockF) : 0;
      const std::uint8_t flagsB = flagsF & MacrocellGrid::kEmpty ? empty->flagsAt(back, blockB) : 0;
      if ((flagsB & MacrocellGrid::kEmpty) &&
          (MacrocellGrid::oneEmptyRun(flagsF, flagsB) ||
           (blockF[0] == blockB[0] && blockF[1] == blockB[1] && blockF[2] == blockB[2]))) {
        std::copy_n(back, 3, front);
        haveFront = false;
        continue;
      }
      if (!haveFront) frontValue = classify.value(front), ++taken;
      const float backValue = classify.value(back);
      ++taken;
      haveFront = true;
      if (!std::isnan(frontValue) && !std::isnan(backValue)) {
        PremultipliedRgba sample =
            classify.segment(classify.segmentPosition(frontValue), classify.segmentPosition(backValue));
        if constexpr (WithEffects) shader.apply(front, plan, k, sample);
        accumulate(acc, transmittance, compensation, sample);
      }
      frontValue = backValue;
      std::copy_n(back, 3, front);
      if (acc.a >= stopAt) break;
    }
  }
  return terminated(acc, stopAt);
}

// marchSegments over a planned ray (uniform axes: positions step in float from each run's first sample).
template <bool WithEffects, class Classifier>
PremultipliedRgba marchPlannedSegments(const RayPlan& plan, const Classifier& classify, const MacrocellGrid* empty,
                                       float stopAt, const EffectShader<Classifier>& shader, std::uint64_t& taken) {
  SampleRuns runs;
  runs.count = plan.pieces;
  for (int i = 0; i < plan.pieces; ++i) runs.first[i] = plan.kA[i], runs.last[i] = plan.kB[i];
  const auto positionAt = [&](int piece, std::int64_t k, float (&u)[3]) {
    const auto i = static_cast<float>(k - plan.kA[piece]);
    for (int a = 0; a < 3; ++a) u[a] = plan.u0[piece][a] + i * plan.du[a];
  };
  return marchSegments<WithEffects>(runs, positionAt, plan, classify, empty, stopAt, shader, taken);
}

// The march along a ray through a brick with stretched axes: positions are
// taken in world space on the same lattice as every brick's (so splits still
// agree) and mapped to the array's local coordinates per sample, the ray
// following each axis's intervals with a cursor. Empty blocks are looked up
// per sample (their samples are not classified).
template <bool WithEffects, class Classifier>
PremultipliedRgba marchStretched(const Ray& ray, const SampleRuns& runs, double step, const Classifier& classify,
                                 const MacrocellGrid* empty, float stopAt, const EffectShader<Classifier>& shader,
                                 bool maximumIntensity, std::uint64_t& taken) {
  constexpr bool kScalarCells = EffectShader<Classifier>::kScalarCells;
  PremultipliedRgba acc;
  float transmittance = 1;
  Compensation compensation;
  float brightest = -1;
  const bool mip = WithEffects && kScalarCells && maximumIntensity;
  RayPlan plan;
  plan.origin = ray.origin, plan.direction = ray.direction;
  std::int64_t cursor[3] = {-1, -1, -1};
  for (int piece = 0; piece < runs.count && acc.a < stopAt; ++piece)
    for (std::int64_t k = runs.first[piece]; k <= runs.last[piece]; ++k) {
      const Vec3 p = ray.origin + (static_cast<double>(k) * step) * ray.direction;
      float u[3];
      for (int a = 0; a < 3; ++a) u[a] = static_cast<float>(classify.sampler().localAlong(a, p[a], cursor[a]));
      std::int64_t block[3];
      if (empty && !mip && empty->emptyAt(u, block)) continue;
      ++taken;
      PremultipliedRgba sample;
      if constexpr (WithEffects && kScalarCells) {
        if (mip) {
          const float v = classify.value(u);
          if (!std::isnan(v)) brightest = std::max(brightest, classify.normalized(v));
          continue;
        }
      }
      if (!classify(u, sample)) continue;
      if constexpr (WithEffects) shader.apply(u, plan, k, sample);
      accumulate(acc, transmittance, compensation, sample);
      if (acc.a >= stopAt) break;
    }
  if (mip) return brightest < 0 ? PremultipliedRgba{} : PremultipliedRgba{brightest, brightest, brightest, brightest};
  return terminated(acc, stopAt);
}

}  // namespace kiln::render::raycast
