// SPDX-License-Identifier: Apache-2.0
// Named colour maps for transfer functions: perceptual sequential maps
// (viridis, magma, inferno, plasma, cividis), a diverging map for signed
// fields (coolwarm), grey, and white (opacity alone shows the value: clouds). Each is 17 samples of matplotlib's CC0 map,
// linearly interpolated.
#pragma once

#include <string>
#include <vector>

#include "kiln/render/transfer_function.h"

namespace kiln::render {

std::vector<std::string> colormapNames();
// Throws InvalidArgument listing the names.
std::vector<TransferFunction::ColorPoint> namedColormap(const std::string& name);

}  // namespace kiln::render
