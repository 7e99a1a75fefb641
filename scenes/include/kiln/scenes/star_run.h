// SPDX-License-Identifier: Apache-2.0
// The demo's star run as solver ranks run it: the grid split into bricks,
// each brick a rank with its own in-situ session rendering every view and
// writing its own dump file per step in the background. The demo, the
// tests and the benchmarks all make their dumps this way.
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include "kiln/core/view.h"
#include "kiln/formats/dump_file.h"
#include "kiln/scenes/decomposition.h"

namespace kiln::scenes {

// The star's views for an image size: an oblique perspective view from
// outside, and an orthographic view from above. Step half a cell.
std::vector<View> starViews(int gridCells, int width, int height);

// Every view kind (for `kiln demo --gallery` and the README): the two above,
// the lon/lat band and both polar caps from the centre, a cut-open
// hemisphere and a stereo pair.
std::vector<View> starViewGallery(int gridCells, int size);

// Renders every brick of one dump step for every view and writes one dump
// file per brick under dumpRoot. The star's time is dumpNumber * 0.4.
void renderStarStep(const std::filesystem::path& dumpRoot, std::uint64_t dumpNumber, int gridCells,
                    const AxisCuts& cuts, const std::vector<View>& views, int threads,
                    const formats::EncodeOptions& encode = {});

}  // namespace kiln::scenes
