// SPDX-License-Identifier: Apache-2.0
// The reference scene format of ../shared/bench/scene.json (a copy is
// scenes/reference/scene.json, built in): two analytic
// volumes on a box, a camera, a transfer function given per cell length, and
// a step in cells. Loaded into kiln's View and TransferFunction, so kiln
// renders exactly what the peer renderers render.
#pragma once

#include <filesystem>
#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "kiln/core/view.h"
#include "kiln/scenes/analytic_fields.h"
#include "kiln/render/transfer_function.h"

namespace kiln::scenes {

struct ReferenceScene {
  std::string name;
  int cellsPerSide = 256;
  std::string dtype = "float32";  // of the raw volume: float32, or uint8 (scaled to the transfer function's [0, 1])
  render::GridFrame grid;       // the volume's cells in world space
  View view;                    // camera, image, step, opacity unit = one cell
  render::TransferFunction transfer = render::TransferFunction::ramp(1);
};

// Throws InvalidArgument naming the file and the key that is missing or wrong.
// opacityScale multiplies every opacity (the scene's "thin" variant is 0.05).
// An empty path, or builtinSceneName(), is the copy of ../shared/bench/scene.json
// built into kiln (scenes/reference/scene.json), so no test needs a file.
ReferenceScene loadReferenceScene(const std::filesystem::path& path, double opacityScale = 1.0);
const char* builtinSceneName();
// The built-in scene's JSON text.
std::string_view builtinReferenceSceneJson();

// "ml" or "star": the scene's analytic volumes. Throws InvalidArgument otherwise.
ScalarField referenceField(const std::string& name);

// Nominal samples, as the peer renderers count them: the sum over the
// view's rays of the path length through `box`, divided by the step.
double nominalSamples(const View& view, const Box3& box);

}  // namespace kiln::scenes
