// SPDX-License-Identifier: Apache-2.0
// The reference scene format of ../shared/bench/scene.json: two analytic
// volumes on a box, a camera, a transfer function given per cell length, and
// a step in cells. Loaded into kiln's View and TransferFunction, so kiln
// renders exactly what the peer renderers render.
#pragma once

#include <filesystem>
#include <string>

#include "kiln/core/view.h"
#include "kiln/jobs/analytic_fields.h"
#include "kiln/render/transfer_function.h"

namespace kiln::jobs {

struct ReferenceScene {
  std::string name;
  int cellsPerSide = 256;
  render::GridFrame grid;       // the volume's cells in world space
  View view;                    // camera, image, step, opacity unit = one cell
  render::TransferFunction transfer = render::TransferFunction::ramp(1);
};

// Throws InvalidArgument naming the file and the key that is missing or wrong.
// opacityScale multiplies every opacity (the scene's "thin" variant is 0.05).
ReferenceScene loadReferenceScene(const std::filesystem::path& path, double opacityScale = 1.0);

// "ml" or "star": the scene's analytic volumes. Throws InvalidArgument otherwise.
ScalarField referenceField(const std::string& name);

}  // namespace kiln::jobs
