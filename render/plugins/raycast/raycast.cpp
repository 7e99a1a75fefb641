// SPDX-License-Identifier: Apache-2.0
// The "raycast" renderer: emission-absorption ray casting, front to back,
// exact across bricks by the sample-lattice contract (sample_lattice.h).
// prepare() builds the classification table and empty-space blocks once per
// brick and view; each layer then plans its rays and marches them, sixteen
// or eight at a time where the CPU has the vectors (packet_kernel.h), one at
// a time otherwise (ray_march.h).
#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <optional>
#include <span>
#include <variant>
#include <vector>
#if defined(__SSE2__)
#include <immintrin.h>
#endif

#include <fmt/format.h>
#include <omp.h>

#ifndef KILN_RAYCAST_EFFECTS
#define KILN_RAYCAST_EFFECTS 1
#define KILN_RAYCAST_NAME "raycast"
#define KILN_RAYCAST_REGISTER registerRaycast
#define KILN_RAYCAST_LIBRARY 1
#endif

#include "kiln/core/camera_rays.h"
#include "kiln/core/error.h"
#include "kiln/render/raycast.h"
#include "plugins/raycast/classifiers.h"
#include "plugins/raycast/packet_kernel.h"
#include "plugins/raycast/ray_march.h"

namespace kiln::render {
namespace raycast {
namespace {

using AnyClassifier =
    std::variant<ScalarClassifier<std::uint8_t>, ScalarClassifier<float>, ColorClassifier<3>, ColorClassifier<4>>;

// Float64 cells are rendered as float32 cells of their normalized values
// (v - min) / (max - min): converted once per prepare, so the packets run
// them, and values far from zero (pressures, temperatures) keep the
// precision of their range rather than of their magnitude.
std::vector<float> normalizedFloats(const Brick& brick) {
  const auto* cells = std::get_if<Float64Cells>(&brick.cells);
  if (!cells) return {};
  const auto alloc = brick.allocatedSize();
  const auto n = static_cast<std::size_t>(alloc[0] * alloc[1] * alloc[2]);
  std::vector<float> out(n);
  const double lo = cells->valueMin, scale = 1.0 / (cells->valueMax - cells->valueMin);
  const double* in = cells->values;
#pragma omp parallel for schedule(static)
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(n); ++i)
    out[static_cast<std::size_t>(i)] = static_cast<float>((in[i] - lo) * scale);
  return out;
}

// The transfer function at the segment table's positions: for 1-byte cells
// the colour table at every half level (linear between levels, as the
// point-sampled table is refined); for float cells the function itself.
std::vector<StraightRgba> segmentSamples(const Brick& brick) {
  constexpr int n = PreIntegrationTable::kEntries;
  std::vector<StraightRgba> samples(n);
  if (const auto* bytes = std::get_if<ScaledByteCells>(&brick.cells)) {
    const ColorTable& t = *bytes->colorTable;
    for (int i = 0; i < n; ++i) {
      const float level = static_cast<float>(i) * 255.0f / (n - 1);
      const auto lo = static_cast<std::size_t>(level);
      const std::size_t hi = std::min<std::size_t>(lo + 1, 255);
      const float w = level - static_cast<float>(lo);
      const StraightRgba &p = t[lo], &q = t[hi];
      samples[static_cast<std::size_t>(i)] = {p.r + w * (q.r - p.r), p.g + w * (q.g - p.g), p.b + w * (q.b - p.b),
                                              p.a + w * (q.a - p.a)};
    }
    return samples;
  }
  const TransferFunction* transfer = nullptr;
  if (const auto* f32 = std::get_if<Float32Cells>(&brick.cells)) transfer = f32->transfer;
  if (const auto* f64 = std::get_if<Float64Cells>(&brick.cells)) transfer = f64->transfer;
  for (int i = 0; i < n; ++i) samples[static_cast<std::size_t>(i)] = transfer->evaluate(static_cast<float>(i) / (n - 1));
  return samples;
}

// What the error budget's level choice needs (step_levels.h). Stretched
// axes, cubic B-splines and maximum intensity take every lattice sample.
StepBudget stepBudget(const Brick& brick, const View& view) {
  StepBudget b;
  if (!(view.maxError > 0) || brick.stretched() || view.reconstruction == Reconstruction::CubicBSpline ||
      view.effects.maximumIntensity)
    return b;
  const Vec3 cell = brick.cellSize();
  b.blockLength = MacrocellGrid::kSize * std::min({cell.x, cell.y, cell.z});
  b.maxLevel = std::clamp(static_cast<int>(std::floor(std::log2(b.blockLength / view.step))), 0, kMaxStepLevel);
  b.maxError = view.maxError;
  b.step = view.step;
  // The longest ray through the domain: from the whole grid where the brick
  // knows it, else the brick (its bound then holds per brick); never more
  // than the view's clip box.
  const Box3 own = brick.worldBox();
  double diagonal = length(own.hi - own.lo);
  if (brick.domainCells[0] > 0 && brick.domainCells[1] > 0 && brick.domainCells[2] > 0)
    diagonal = length(Vec3{static_cast<double>(brick.domainCells[0]) * brick.grid.cellSize.x,
                           static_cast<double>(brick.domainCells[1]) * brick.grid.cellSize.y,
                           static_cast<double>(brick.domainCells[2]) * brick.grid.cellSize.z});
  const Vec3 clip = view.clipBox.hi - view.clipBox.lo;
  if (std::isfinite(length(clip))) diagonal = std::min(diagonal, length(clip));
  b.domainDiagonal = diagonal;
  return b;
}

AnyClassifier makeClassifier(const Brick& brick, const View& view, const std::vector<float>& normalized) {
  // Without opacity correction each sample uses the table alpha as is.
  const double exponent = view.opacityCorrection ? view.step / view.opacityUnitLength : 1.0;
  const Reconstruction mode = view.reconstruction;
  const bool pre = view.integration == Integration::PreIntegrated;
  if (pre && (std::holds_alternative<Rgb8Cells>(brick.cells) || std::holds_alternative<Rgba8Cells>(brick.cells)))
    throw InvalidArgument(fmt::format("brick {}: view {} '{}' is pre-integrated; expected scalar cells (RGB and RGBA "
                                      "cells carry their colour, there is no transfer function to integrate)",
                                      brick.id, view.id, view.name));
  const auto segments = pre ? PreIntegrationTable::get(segmentSamples(brick), exponent) : nullptr;
  const StepBudget budget = stepBudget(brick, view);
  if (pre && budget.active())
    throw InvalidArgument(fmt::format("view {} '{}': an error budget with pre-integration; expected one of them "
                                      "(pre-integrated steps of several lattice samples are not built yet)",
                                      view.id, view.name));
  const int levels = budget.active() ? budget.maxLevel + 1 : 1;
  return std::visit(
      [&](const auto& cells) -> AnyClassifier {
        using T = std::decay_t<decltype(cells)>;
        if constexpr (std::is_same_v<T, ScaledByteCells>) {
          std::vector<CorrectedTable> tables(static_cast<std::size_t>(levels));
          for (int m = 0; m < levels; ++m) {
            CorrectedTable table;
            for (const StraightRgba& c : *cells.colorTable) table.add(c, exponent * (1 << m));
            tables[static_cast<std::size_t>(m)] = table.refined(8);
          }
          return ScalarClassifier<std::uint8_t>(cells.values, brick, 0.0f, 255.0f, std::move(tables), mode, segments,
                                                budget);
        } else if constexpr (std::is_same_v<T, Float32Cells> || std::is_same_v<T, Float64Cells>) {
          // 1024 exact evaluations (expm1/log1p each), refined 8x by interpolation:
          // a render call of a small brick must not pay for 8192 of them.
          constexpr int kEntries = 1024;
          std::vector<CorrectedTable> tables(static_cast<std::size_t>(levels));
          for (int m = 0; m < levels; ++m) {
            CorrectedTable table;
            for (int i = 0; i < kEntries; ++i)
              table.add(cells.transfer->evaluate(static_cast<float>(i) / (kEntries - 1)), exponent * (1 << m));
            tables[static_cast<std::size_t>(m)] = table.refined(8);
          }
          if constexpr (std::is_same_v<T, Float64Cells>)
            return ScalarClassifier<float>(normalized.data(), brick, 0.0f, 1.0f, std::move(tables), mode, segments,
                                           budget);
          else
            return ScalarClassifier<float>(cells.values, brick, cells.valueMin, cells.valueMax, std::move(tables), mode,
                                           segments, budget);
        } else if constexpr (std::is_same_v<T, Rgb8Cells>) {
          return ColorClassifier<3>(cells.values, brick, cells.opacity, exponent, mode);
        } else {
          return ColorClassifier<4>(cells.values, brick, 0.0f, exponent, mode);
        }
      },
      brick.cells);
}

// What every layer of one brick and view shares.
class PreparedRaycast final : public PreparedBrick {
 public:
  PreparedRaycast(const Brick& brick, const View& view)
      : PreparedBrick(brick, view), normalized(normalizedFloats(brick)), classifier(makeClassifier(brick, view, normalized)) {}
  std::vector<float> normalized;  // float64 cells only
  AnyClassifier classifier;
};

// The packet kernels' view of a scalar classifier, or nullopt when the
// packets cannot take this brick and view.
template <class Classifier>
std::optional<PacketContext> packetContext(const Classifier& classify, const View& view, const Brick& brick,
                                           bool scalarEffects) {
  constexpr bool bytes = std::is_same_v<Classifier, ScalarClassifier<std::uint8_t>>;
  if constexpr (!bytes && !std::is_same_v<Classifier, ScalarClassifier<float>>) {
    return std::nullopt;
  } else {
    const auto& sampler = classify.sampler();
    if (scalarEffects || classify.mode() != Reconstruction::Trilinear || brick.ghostWidth < 1 ||
        sampler.cells() >= (std::int64_t{1} << 31) || classify.table().size() >= (1u << 28))
      return std::nullopt;
    const Effects& fx = view.effects;
    const MacrocellGrid* empty = classify.macrocells();
    PacketContext c;
    c.values = sampler.values();
    c.bytes = bytes;
    c.lastReadable = static_cast<int>(sampler.cells() - 4);
    c.strideY = static_cast<int>(sampler.strideY());
    c.strideZ = static_cast<int>(sampler.strideZ());
    c.table = classify.table().data();
    c.tableLast = static_cast<int>(classify.table().size() - 1);
    c.scale = classify.scale();
    c.offset = classify.offset();
    c.stopAt = static_cast<float>(view.earlyTermination);
    if (classify.segments() && !(KILN_RAYCAST_EFFECTS && fx.maximumIntensity)) {
      c.segments = classify.segments()->data();
      c.segmentScale = classify.segmentScale();
      c.segmentOffset = classify.segmentOffset();
      for (const PreIntegrationTable::ClearRun& run : classify.segments()->clearRuns()) {
        if (c.clearRuns == PacketContext::kMaxClearRuns) break;
        c.clearFrom[c.clearRuns] = static_cast<float>(run.from), c.clearTo[c.clearRuns] = static_cast<float>(run.to);
        ++c.clearRuns;
      }
      // A step's back end may lie a step past the brick: clamped into the array.
      const auto alloc = brick.allocatedSize();
      for (int a = 0; a < 3; ++a) c.lastPosition[a] = static_cast<float>(alloc[a] - 1) - 1.0f / 1024;
    }
    // Maximum intensity ignores the classification, so blocks it calls empty are not.
    c.empty = empty && !(KILN_RAYCAST_EFFECTS && fx.maximumIntensity) ? empty->flags() : nullptr;
    c.leaps = c.empty ? empty->leaps() : nullptr;
    for (int a = 0; a < 3; ++a) c.blocks[a] = empty ? static_cast<int>(empty->counts()[a]) : 1;
    if (classify.stepTables() && c.empty) {  // the error budget's steps
      c.table = classify.stepTables();
      c.stepLevels = classify.stepLevels();
    }
    if (KILN_RAYCAST_EFFECTS && fx.maximumIntensity) {
      c.effect = PacketEffect::MaximumIntensity;
    } else if (KILN_RAYCAST_EFFECTS && fx.depthCue > 0) {
      c.effect = PacketEffect::DepthCue;
      c.cue = fx.depthCue;
      c.cueNear = static_cast<float>(fx.cueNear);
      c.cueScale = static_cast<float>(1.0 / (fx.cueFar - fx.cueNear));
      c.step = static_cast<float>(view.step);
    }
    return c;
  }
}

// Scratch of marchLayersTogether, per thread.
struct FusedLayers {
  std::vector<SampleRuns> runs;       // [lane * layers + layer]
  std::vector<std::int32_t> ends;     // [lane * layers + layer]
  std::vector<PremultipliedRgba> out; // [layer * kMaxPacketLanes + lane]
  // Kept here, not on the stack: a lane array (3.5 KiB) or a RayPlan is
  // zeroed where it is declared, per packet or per lane (rep stos, slow to
  // start for small sizes: a fifth of this function's time).
  std::vector<PacketLane> lanes = std::vector<PacketLane>(kMaxPacketLanes);
  RayPlan plan;  // planRay sets what it uses
};

// One packet of rays across every layer in a single march, when each lane's
// layers are single runs that follow each other along the ray in layer
// order (the view from the shells' centre). False (nothing written) when
// some lane's are not: the caller marches the layers one by one.
template <class Sampler, class ScalarMarch>
bool marchLayersTogether(const PacketContext& context, const Sampler& sampler, const View& view,
                         const LayeredSampleRuns& layeredRuns, const Ray* laneRays, const OwnedRange* ranges, int width,
                         int x0, int y, std::span<PartialPlane> partials, const ScalarMarch& march, FusedLayers& f,
                         std::uint64_t& taken) {
  const std::size_t layers = partials.size();
  f.runs.resize(layers * static_cast<std::size_t>(width));
  f.ends.assign(layers * static_cast<std::size_t>(width), 0);
  PacketLane* lanes = f.lanes.data();
  for (int l = 0; l < width; ++l) {
    lanes[l] = {};
    const std::span<SampleRuns> runs(f.runs.data() + static_cast<std::size_t>(l) * layers, layers);
    layeredRuns(laneRays[l], ranges[l], runs);
    std::int64_t first = -1, next = 0;
    std::uint32_t firstLayer = 0;
    std::int32_t* ends = f.ends.data() + static_cast<std::size_t>(l) * layers;
    for (std::size_t k = 0; k < layers; ++k) {
      const SampleRuns& r = runs[k];
      if (r.count == 2 || (r.count == 1 && first >= 0 && r.first[0] != next)) return false;
      if (r.count == 1) {
        if (first < 0) first = r.first[0], firstLayer = static_cast<std::uint32_t>(k);
        next = r.last[0] + 1;
      }
      ends[k] = first < 0 ? 0 : static_cast<std::int32_t>(next - first);
    }
    if (first < 0) continue;
    if (next - first >= kMaxLaneSteps) return false;
    // The run starts where the first layer with samples does, as planRay would start it.
    RayPlan& plan = f.plan;
    planRay(laneRays[l], runs[firstLayer], view, sampler, plan);
    lanes[l] = {true, next - first, {plan.u0[0][0], plan.u0[0][1], plan.u0[0][2]}, {plan.du[0], plan.du[1], plan.du[2]},
                static_cast<float>(static_cast<double>(first) * view.step),
                static_cast<std::int32_t>(first & ((1 << kMaxStepLevel) - 1)), ends};
  }
  // A layer the march jumps over (empty space) is not written: clear.
  f.out.resize(layers * kMaxPacketLanes);
  for (std::size_t k = 0; k < layers; ++k) std::fill_n(f.out.begin() + static_cast<std::ptrdiff_t>(k * kMaxPacketLanes), width, PremultipliedRgba{});
  const std::uint64_t scalar = marchPacketLayers(context, lanes, static_cast<int>(layers), f.out.data(), taken);
  const auto lanesHere = static_cast<std::size_t>(std::min(width, partials.front().rect.x1 - x0));
  for (std::size_t l = 0; scalar != 0 && l < lanesHere; ++l) {
    if (!((scalar >> l) & 1u)) continue;
    // A non-finite value: the scalar loop redoes the lane, layer by layer.
    for (std::size_t k = 0; k < layers; ++k) {
      if (f.runs[l * layers + k].count == 0) continue;
      RayPlan plan;
      planRay(laneRays[l], ranges[l], view, partials[k].layer, sampler, plan);
      f.out[k * kMaxPacketLanes + l] = march(plan, taken);
    }
  }
  // Each layer's lanes are a run of pixels in its row; a lane without
  // samples in a layer is transparent there, as the partial already is.
  for (std::size_t k = 0; k < layers; ++k) {
    const PremultipliedRgba* from = f.out.data() + k * kMaxPacketLanes;
    PremultipliedRgba* to = &partials[k].at(x0, y);
#if defined(__SSE2__)
    // Streamed past the cache (castRays fences each row): 16 layers of a
    // frame are far more than it holds, and an ordinary store would first
    // read each line back (1.19-1.21x one layer against 1.23-1.25x, Xeon).
    static_assert(sizeof(PremultipliedRgba) == 16, "a pixel is one aligned 16-byte store");
    assert(reinterpret_cast<std::uintptr_t>(to) % 16 == 0);  // operator new's alignment, pixels of 16 bytes
    for (std::size_t l = 0; l < lanesHere; ++l) _mm_stream_ps(&to[l].r, _mm_loadu_ps(&from[l].r));
#else
    for (std::size_t l = 0; l < lanesHere; ++l) to[l] = from[l];  // a few pixels: no memmove call
#endif
  }
  return true;
}

// Casts the rays of one brick for every partial given (one per layer, all
// of the brick's rectangle): each ray is made and met with the brick once;
// seen from inside the shells, a packet marches once across every layer
// (marchLayersTogether), otherwise it is planned and marched per layer.
template <class Classifier>
void castRays(const Classifier& classify, const View& view, const Brick& brick, bool allowPackets,
              const RenderOptions& options, std::span<PartialPlane> partials) {
  const CameraRays rays(view);
  const Box3 owned = intersect(partials.front().brickBox, view.clipBox);
  const PixelRect rect = partials.front().rect;
  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
  const float stopAt = static_cast<float>(view.earlyTermination);
  const MacrocellGrid* empty = classify.macrocells();
  const Effects& fx = view.effects;
  const EffectShader<Classifier> shader(view, classify);
#if KILN_RAYCAST_EFFECTS
  // Maximum intensity replaces compositing; it and depth cueing run in the
  // packets, shading and the highlight need the scalar loop.
  const bool withEffects = fx.any();
  const bool scalarEffects = !fx.maximumIntensity && (fx.shading || fx.highlightWidth > 0);
#else
  constexpr bool withEffects = false;  // the comparison build: no optional effect compiled in
  constexpr bool scalarEffects = false;
#endif
  // Pre-integrated views march steps between sample pairs (maximum intensity
  // looks at values, not integrals: it point-samples).
  bool segments = false;
  if constexpr (requires { classify.segments(); }) segments = classify.segments() && !(withEffects && fx.maximumIntensity);
  const auto march = [&](const RayPlan& plan, std::uint64_t& taken) {
    if constexpr (requires { classify.segments(); }) {
      if (segments)
        return withEffects ? marchPlannedSegments<KILN_RAYCAST_EFFECTS != 0>(plan, classify, empty, stopAt, shader, taken)
                           : marchPlannedSegments<false>(plan, classify, empty, stopAt, shader, taken);
    }
    if (withEffects)
      return marchScalar<KILN_RAYCAST_EFFECTS != 0>(plan, classify, empty, stopAt, shader, fx.maximumIntensity, taken);
    return marchScalar<false>(plan, classify, empty, stopAt, shader, false, taken);
  };

  if (classify.sampler().stretched()) {
    // Stretched axes map each sample's world position to the array (no packets).
    if (options.stats) options.stats->kernel = "scalar stretched";
    std::uint64_t taken = 0;
#pragma omp parallel for num_threads(threads) schedule(dynamic, 1) reduction(+ : taken)
    for (int y = rect.y0; y < rect.y1; ++y)
      for (int x = rect.x0; x < rect.x1; ++x) {
        const Ray ray = rays.throughPixel(x, y);
        const OwnedRange range = ownedRange(ray, owned, view.step);
        if (range.empty()) continue;
        for (PartialPlane& partial : partials) {
          const SampleRuns runs = layerSampleRuns(ray, view, partial.layer, range);
          if (runs.count == 0) continue;
          if constexpr (requires { classify.segments(); }) {
            if (segments) {
              std::int64_t cursor[3] = {-1, -1, -1};
              const auto positionAt = [&](int, std::int64_t k, float (&u)[3]) {
                const Vec3 p = ray.origin + (static_cast<double>(k) * view.step) * ray.direction;
                for (int a = 0; a < 3; ++a) u[a] = static_cast<float>(classify.sampler().localAlong(a, p[a], cursor[a]));
              };
              RayPlan plan;
              plan.origin = ray.origin, plan.direction = ray.direction;
              partial.at(x, y) =
                  withEffects ? marchSegments<KILN_RAYCAST_EFFECTS != 0>(runs, positionAt, plan, classify, empty, stopAt,
                                                                        shader, taken)
                              : marchSegments<false>(runs, positionAt, plan, classify, empty, stopAt, shader, taken);
              continue;
            }
          }
          partial.at(x, y) =
              withEffects ? marchStretched<KILN_RAYCAST_EFFECTS != 0>(ray, runs, view.step, classify, empty, stopAt,
                                                                     shader, fx.maximumIntensity, taken)
                          : marchStretched<false>(ray, runs, view.step, classify, empty, stopAt, shader, false, taken);
        }
      }
    if (options.stats) options.stats->samplesTaken += taken;
    return;
  }

  std::optional<PacketContext> context;
  int width = 0;
  if (allowPackets) {
    context = packetContext(classify, view, brick, scalarEffects);
    width = context ? packetLanes() : 0;
    if (width == 0) context.reset();
  }
  if (options.stats)
    options.stats->kernel = context ? fmt::format("packets {} x{}", packetTargetName(), width) : "scalar";

  // Several layers of a plain or depth-cued view march each packet once
  // where every ray crosses the shells outward in layer order: from an eye
  // inside the innermost shell (rays from outside cut shells in two).
  bool fuseLayers = context && partials.size() > 1 && context->effect != PacketEffect::MaximumIntensity &&
                    view.shellRadii.size() >= 2 &&
                    length(view.camera.eye - view.sphereClip.centre) < view.shellRadii.front();
  for (std::size_t k = 0; k < partials.size(); ++k) fuseLayers = fuseLayers && partials[k].layer == k;
  fuseLayers = fuseLayers && !segments;  // pre-integrated layers march one by one
  if constexpr (requires { classify.stepTables(); })
    fuseLayers = fuseLayers && !classify.stepTables();  // and so do layers with an error budget
  const LayeredSampleRuns layeredRuns(view);
  std::uint64_t taken = 0;
#pragma omp parallel for num_threads(threads) schedule(dynamic, 1) reduction(+ : taken)
  for (int y = rect.y0; y < rect.y1; ++y) {
    RayPlan plan[kMaxPacketLanes];
    FusedLayers fused;
    if (!context) {
      for (int x = rect.x0; x < rect.x1; ++x) {
        const Ray ray = rays.throughPixel(x, y);
        const OwnedRange range = ownedRange(ray, owned, view.step);
        if (range.empty()) continue;
        for (PartialPlane& partial : partials) {
          planRay(ray, layeredRuns(ray, range, partial.layer), view, classify.sampler(), plan[0]);
          if (plan[0].pieces > 0) partial.at(x, y) = march(plan[0], taken);
        }
      }
      continue;
    }
    PacketLane lanes[kMaxPacketLanes];
    PremultipliedRgba out[kMaxPacketLanes];
    Ray laneRays[kMaxPacketLanes];
    OwnedRange ranges[kMaxPacketLanes];
    for (int x0 = rect.x0; x0 < rect.x1; x0 += width) {
      bool anyRay = false;
      const int here = std::min(width, rect.x1 - x0);
      rays.throughRow(x0, y, here, laneRays);
      for (int l = 0; l < width; ++l) {
        ranges[l] = {};
        if (l >= here) continue;
        ranges[l] = ownedRange(laneRays[l], owned, view.step);
        anyRay |= !ranges[l].empty();
      }
      if (!anyRay) continue;
      if (fuseLayers && marchLayersTogether(*context, classify.sampler(), view, layeredRuns, laneRays, ranges, width, x0,
                                            y, partials, march, fused, taken))
        continue;
      for (PartialPlane& partial : partials) {
        std::uint64_t scalar = 0;
        for (int l = 0; l < width; ++l) {
          plan[l].pieces = 0;
          if (!ranges[l].empty())
            planRay(laneRays[l], layeredRuns(laneRays[l], ranges[l], partial.layer), view, classify.sampler(), plan[l]);
        }
        // The lanes are read from the plans once all are made: read right
        // after planRay, a lane's du pair came in one 8-byte load from two
        // 4-byte stores still in flight (a store-forwarding stall per lane).
        for (int l = 0; l < width; ++l) {
          const RayPlan& p = plan[l];
          lanes[l] = {};
          const std::int64_t steps = p.kB[0] - p.kA[0] + 1;
          if (p.pieces == 1 && steps < kMaxLaneSteps)
            lanes[l] = {true, steps, {p.u0[0][0], p.u0[0][1], p.u0[0][2]}, {p.du[0], p.du[1], p.du[2]},
                        static_cast<float>(static_cast<double>(p.kA[0]) * view.step),
                        static_cast<std::int32_t>(p.kA[0] & ((1 << kMaxStepLevel) - 1))};
          else if (p.pieces > 0)  // two runs, or one longer than a lane counts
            scalar |= std::uint64_t{1} << l;
        }
        scalar |= marchPacket(*context, lanes, out, taken);
        for (int l = 0; l < width && x0 + l < rect.x1; ++l) {
          if (scalar & (std::uint64_t{1} << l)) out[l] = march(plan[l], taken);
          if (plan[l].pieces > 0) partial.at(x0 + l, y) = out[l];
        }
      }
    }
#if defined(__SSE2__)
    if (fuseLayers) _mm_sfence();  // the row's streamed layer pixels, before anyone reads them
#endif
  }
  if (options.stats) options.stats->samplesTaken += taken;
}

class RaycastRenderer final : public Renderer {
 public:
  explicit RaycastRenderer(RaycastOptions options) : options_(options) {}
  std::string_view name() const override { return KILN_RAYCAST_NAME; }

 protected:
  std::unique_ptr<PreparedBrick> prepareBrick(const Brick& brick, const View& view, int threads) const override {
    // The empty-space blocks are built by an OpenMP loop: give it the call's threads.
    struct ThreadCount {
      int previous = omp_get_max_threads();
      explicit ThreadCount(int n) { if (n > 0) omp_set_num_threads(n); }
      ~ThreadCount() { omp_set_num_threads(previous); }
    } scoped(threads);
    return std::make_unique<PreparedRaycast>(brick, view);
  }

  void renderInto(const PreparedBrick& prepared, std::uint32_t layer, const RenderOptions& options,
                  PartialPlane& partial) const override {
    (void)layer;  // partial.layer says it
    renderLayersInto(prepared, options, std::span(&partial, 1));
  }

  void renderLayersInto(const PreparedBrick& prepared, const RenderOptions& options,
                        std::span<PartialPlane> partials) const override {
    const auto& p = static_cast<const PreparedRaycast&>(prepared);
    const bool packets = options_.packets && std::getenv("KILN_SCALAR") == nullptr;
    std::visit(
        [&](const auto& classify) {
          castRays(classify, p.view(), p.brick(), packets, options, partials);
          if constexpr (requires { classify.blocksOverBudget(); })
            if (options.stats) options.stats->blocksOverBudget += classify.blocksOverBudget();
        },
        p.classifier);
  }

 private:
  RaycastOptions options_;
};

}  // namespace
}  // namespace raycast

// The library's plugin is built with effects; bench_effects builds this file
// again without them (KILN_RAYCAST_EFFECTS=0) as "raycast-plain" to show the
// plain view pays nothing for them.
void KILN_RAYCAST_REGISTER() {
  registerRenderer(KILN_RAYCAST_NAME, [] { return std::make_unique<raycast::RaycastRenderer>(RaycastOptions{}); });
}

#if KILN_RAYCAST_LIBRARY
std::unique_ptr<Renderer> createRaycastRenderer(RaycastOptions options) {
  return std::make_unique<raycast::RaycastRenderer>(options);
}

std::vector<std::string> raycastPacketTargets() { return raycast::packetTargets(); }

bool useRaycastPacketTarget(std::string_view name) { return raycast::usePacketTarget(name); }
#endif

}  // namespace kiln::render
