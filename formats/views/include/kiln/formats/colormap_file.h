// SPDX-License-Identifier: Apache-2.0
// Colour maps from a text file: lines "f r g b [a]" (a piecewise-linear
// transfer function), or 256 lines "r g b [a]" (a color table); '#' starts
// a comment. Without alpha, opacity ramps from 0 to `opacity` at the top.
#pragma once

#include <filesystem>

#include "kiln/render/transfer_function.h"

namespace kiln::formats {

// Throws IoError or InvalidArgument naming the file and line.
render::TransferFunction readColormapFile(const std::filesystem::path& path, double opacity);

}  // namespace kiln::formats
