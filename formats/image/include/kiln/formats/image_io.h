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
#include <memory>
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

// Writes an image a band of rows at a time, for targets too large to hold
// whole: rows go to a temporary file that close() renames into place (and
// the destructor removes when close() was never reached). `alpha` false
// writes PNG as RGB (the caller knows the image is opaque).
class ImageRowWriter {
 public:
  ImageRowWriter(const std::filesystem::path& path, int width, int height, bool alpha,
                 const ImageWriteOptions& options = {});
  ~ImageRowWriter();
  ImageRowWriter(const ImageRowWriter&) = delete;
  ImageRowWriter& operator=(const ImageRowWriter&) = delete;
  // The next rows.height rows, top to bottom; rows.width is the image's.
  void write(const RgbaImage& rows);
  void close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Reads an image back as premultiplied float RGBA (alpha 1 when the file has
// none). Used by tests and by `kiln diff`-style tools.
RgbaImage readImage(const std::filesystem::path& path);

}  // namespace kiln::formats
