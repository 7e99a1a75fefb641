// SPDX-License-Identifier: Apache-2.0
// Finished images on disk, through OpenImageIO. The format follows the file
// extension: .png (8 or 16 bits; RGB when opaque, straight-alpha RGBA
// otherwise), .ppm (8-bit RGB, the image over black) and .exr (float,
// premultiplied RGBA, as EXR stores it). Pixels stay float until here and are
// rounded once, to nearest. PNG's straight colour is divided out in float
// before rounding, so low alpha keeps full colour precision; fully
// transparent pixels are stored as 0,0,0,0 (premultiplied, they hold nothing).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "kiln/core/partial_plane.h"

namespace kiln::formats {

// "OpenImageIO X.Y.Z", for `kiln features`.
std::string imageLibraryVersion();

// Extensions writeImage accepts, without the dot.
const std::vector<std::string>& imageExtensions();

// Writes atomically: a temporary file in the same folder, then a rename.
// Pixel values are written as they are (no colour-space conversion); NaN or
// out-of-range values must be removed before (finish does). Throws IoError
// naming the path, InvalidArgument for an unknown extension.
struct ImageWriteOptions {
  int pngBits = 8;       // 8 or 16
  bool exrHalf = false;  // EXR channels as half instead of float
};
void writeImage(const std::filesystem::path& path, const RgbaImage& image, const ImageWriteOptions& options = {});

// Reads an image back as premultiplied float RGBA (alpha 1 when the file has
// none). Used by tests and by `kiln diff`-style tools.
RgbaImage readImage(const std::filesystem::path& path);

}  // namespace kiln::formats
