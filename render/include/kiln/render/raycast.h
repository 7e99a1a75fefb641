// SPDX-License-Identifier: Apache-2.0
// The "raycast" plugin's own knobs, for tests and benchmarks (a view asks
// for the plugin by name through the registry, with the defaults).
//
// | View parameter     | meaning                                             |
// |--------------------|-----------------------------------------------------|
// | step               | world distance between samples, t = k * step        |
// | opacityUnitLength  | length over which a table alpha is the opacity      |
// | earlyTermination   | stop a ray once its opacity reaches this (1: off)   |
// | reconstruction     | trilinear (packets), nearest, cubic B-spline        |
// | effects            | shading, depth cue, maximum intensity, highlight    |
// | clipping           | clip box, near/far, half-spaces, sphere, shells     |
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "kiln/render/renderer.h"

namespace kiln::render {

struct RaycastOptions {
  // false: the scalar loop for every ray (the packets' reference).
  bool packets = true;
};

std::unique_ptr<Renderer> createRaycastRenderer(RaycastOptions options = {});

// The SIMD targets the packet kernels were compiled for that this CPU
// runs, best first (Highway names: "AVX3", "AVX2", "SSE4", "NEON", ...).
std::vector<std::string> raycastPacketTargets();
// Pins the packet kernels to one of those for this process ("" restores the
// best; KILN_PACKET_TARGET does the same from the environment). False for
// a target this machine lacks. RenderStats::kernel says which ran.
bool useRaycastPacketTarget(std::string_view name);

}  // namespace kiln::render
