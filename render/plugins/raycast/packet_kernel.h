// SPDX-License-Identifier: Apache-2.0
// Ray packets: neighbouring rays of a row march together, one per SIMD lane,
// each at its own pace (empty-space jumps differ per lane), for scalar cells
// (float or 1-byte) with ghosts and trilinear reconstruction. Written once
// with Google Highway and compiled for every vector target (AVX-512, AVX2,
// SSE4 on x86; NEON, SVE on Arm); the best one this CPU has is chosen at
// run time. A lane that meets a NaN or infinite value, or a ray cut in two
// by a shell, is handed back to the scalar loop, which gives it the same result.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "kiln/core/pixel.h"

namespace kiln::render::raycast {

inline constexpr int kMaxPacketLanes = 64;  // SVE and RVV may have up to 2048-bit vectors

// What a kernel instantiation does beyond emission-absorption.
enum class PacketEffect : int { Plain = 0, DepthCue = 1, MaximumIntensity = 2 };

// The most samples one lane's run may have (its index is a 32-bit lane);
// longer runs go to the scalar loop.
inline constexpr std::int64_t kMaxLaneSteps = std::int64_t{1} << 30;

struct PacketLane {
  bool active = false;
  std::int64_t steps = 0;  // samples in the lane's run, under kMaxLaneSteps
  float u0[3]{}, du[3]{};  // first sample and step, in local cell coordinates
  float t0 = 0;            // ray parameter of the run's first sample (depth cueing)
  std::int32_t phase = 0;  // the run's first lattice index mod 8 (error-budget steps stay aligned)
  // marchPacketLayers: where each layer's samples end, as a count from the
  // run's start (exclusive; a layer without samples ends where the one
  // before it did); the last is `steps`.
  const std::int32_t* ends = nullptr;
};

struct PacketContext {
  const void* values = nullptr;  // float or std::uint8_t cells, ghosts included
  bool bytes = false;
  PacketEffect effect = PacketEffect::Plain;
  int lastReadable = 0;  // 1-byte cells: the last index a 4-byte gather may start at
  int strideY = 0, strideZ = 0;
  const float* table = nullptr;  // premultiplied r, g, b, a per entry
  int tableLast = 0;
  // Error budget: `table` holds stepLevels + 1 tables of tableLast + 1
  // entries (for steps of 1, 2, 4, ... samples), each block's level in bits
  // 1-2 of its `empty` flag; a lane steps budgetStep() samples (step_levels.h).
  int stepLevels = 0;
  float scale = 1, offset = 0;  // value -> table position
  // Per empty-space block, its flags and its leap (MacrocellGrid::flags,
  // leaps; may be null), padded for 4-byte gathers.
  const std::uint8_t* empty = nullptr;
  const std::uint8_t* leaps = nullptr;
  int blocks[3] = {1, 1, 1};
  float stopAt = 1;
  // Depth cueing: colour times 1 - cue * clamp((t - cueNear) * cueScale, 0, 1), t = t0 + j * step.
  float cue = 0, cueNear = 0, cueScale = 0, step = 0;
  // Pre-integration (null: point sampling): step j of a lane takes the entry
  // of the segment table (preintegration.h) for its values at j and j + 1,
  // the back end clamped into the array at lastPosition.
  const float* segments = nullptr;
  float segmentScale = 1, segmentOffset = 0;
  // The longest of the table's clear runs (PreIntegrationTable::clearRuns),
  // as positions: a step inside one is not looked up (its entries are zero).
  static constexpr int kMaxClearRuns = 4;
  int clearRuns = 0;
  float clearFrom[kMaxClearRuns] = {}, clearTo[kMaxClearRuns] = {};
  float lastPosition[3] = {0, 0, 0};
};

// Lanes the kernel marches at once on the chosen target; 0 where only an
// emulated target exists (the scalar loop is then faster).
int packetLanes();
// The chosen target's name ("AVX3", "AVX2", "SSE4", "NEON", ...).
std::string packetTargetName();
// Marches packetLanes() lanes; returns one bit per lane the scalar loop must redo.
std::uint64_t marchPacket(const PacketContext& context, const PacketLane* lanes, PremultipliedRgba* out,
                          std::uint64_t& taken);

// The same for runs that cross `layers` shell layers (PacketLane::ends),
// each layer's colour to out[layer * kMaxPacketLanes + lane]: one march per
// ray for every shell. Plain and depth-cued views.
std::uint64_t marchPacketLayers(const PacketContext& context, const PacketLane* lanes, int layers,
                                PremultipliedRgba* out, std::uint64_t& taken);

// The targets compiled in that this CPU supports, best first.
std::vector<std::string> packetTargets();
// Runs the kernels on one of packetTargets() (for tests and benchmarks);
// "" restores the best. False for a name not in the list.
bool usePacketTarget(std::string_view name);

}  // namespace kiln::render::raycast
