// SPDX-License-Identifier: Apache-2.0
// `kiln render --scene SCENE.json --volume FILE.raw|ml|star`: the reference
// scene rendered as a solver would (bricks, a session per brick), timed as
// the peer renderers time it, finished into an image or left as dumps.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>

#include "kiln/core/view.h"
#include "kiln/formats/dump_file.h"

namespace kiln::pipelines {

struct SceneRenderOptions {
  std::filesystem::path scene;   // empty: the built-in reference scene
  std::string volume;            // a raw file in the scene's layout, or "ml" / "star" (analytic, no file)
  double opacityScale = 1;
  int threads = 0;
  formats::EncodeOptions encode;  // with dumpRoot: the dumps' compression
  std::array<int, 3> bricks{1, 1, 1};  // render as that many ranks would, then composite
  std::filesystem::path image;   // finished image
  std::filesystem::path dumpRoot;  // or/and dumps (dump 0)
  int repeat = 0;                // > 0: render that many times and time the best
  Integration integration = Integration::PointSampled;
  double stepCells = 0;          // > 0: the step in cells instead of the scene's
  double maxError = 0;           // > 0: the view's error budget
};

struct SceneRenderSummary {
  double bestSeconds = 0;        // render of all bricks, best of the repeats
  double nominalSamples = 0;
  std::uint64_t samplesTaken = 0;
  int runs = 0;
};

// Throws naming the file and what is wrong.
SceneRenderSummary renderScene(const SceneRenderOptions& options);

}  // namespace kiln::pipelines
