// SPDX-License-Identifier: Apache-2.0
// The reference scene format of ../shared/bench/scene.json: two analytic
// volumes on a box, a camera, a transfer function given per cell length, and
// a step in cells. Loaded into kiln's View and TransferFunction, so kiln
// renders exactly what the peer renderers render.
#pragma once

#include <filesystem>
#include <array>
#include <cstdint>
#include <string>

#include "kiln/core/view.h"
#include "kiln/jobs/analytic_fields.h"
#include "kiln/render/transfer_function.h"

namespace kiln::jobs {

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
ReferenceScene loadReferenceScene(const std::filesystem::path& path, double opacityScale = 1.0);

// "ml" or "star": the scene's analytic volumes. Throws InvalidArgument otherwise.
ScalarField referenceField(const std::string& name);

// Nominal samples, as the peer renderers count them: the sum over the
// view's rays of the path length through `box`, divided by the step.
double nominalSamples(const View& view, const Box3& box);

struct SceneRenderOptions {
  std::filesystem::path scene;
  std::string volume;            // a raw file in the scene's layout, or "ml" / "star" (analytic, no file)
  double opacityScale = 1;
  int threads = 0;
  std::array<int, 3> bricks{1, 1, 1};  // render as that many ranks would, then composite
  std::filesystem::path image;   // finished image
  std::filesystem::path dumpRoot;  // or/and dumps (dump 0)
  int repeat = 0;                // > 0: render that many times and time the best
};

struct SceneRenderSummary {
  double bestSeconds = 0;        // render of all bricks, best of the repeats
  double nominalSamples = 0;
  std::uint64_t samplesTaken = 0;
  int runs = 0;
};

// `kiln render --scene SCENE.json --volume FILE.raw`. Throws naming the file and what is wrong.
SceneRenderSummary renderScene(const SceneRenderOptions& options);

}  // namespace kiln::jobs
