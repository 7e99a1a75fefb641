// SPDX-License-Identifier: Apache-2.0
// Finished images on disk. The format follows the file extension: .png
// (lodepng + libdeflate, or libspng for bands of rows; 8 or 16 bits; RGB when opaque, straight-alpha RGBA otherwise),
// .ppm (8-bit RGB, the image over black) and .exr (float, premultiplied
// RGBA, as EXR stores it; through OpenImageIO in a module loaded on first
// use, so programs that never touch EXR never load its ~260 libraries). Pixels stay float until here and are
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

// "lodepng X with libdeflate Y, libspng Z; EXR: OpenImageIO X.Y.Z (loaded on demand)", for `kiln features`.
std::string imageLibraryVersion();

// Extensions writeImage accepts, without the dot.
const std::vector<std::string>& imageExtensions();

struct ImageWriteOptions {
  int pngBits = 8;       // 8 or 16
  // Deflate level 0..9 (libdeflate's, or zlib's for bands of rows). 1 (with
  // the UP filter) is several times faster to write than 6 for ~10-20 %
  // larger files (bench_finish prints both).
  int pngCompression = 1;
  bool exrHalf = false;  // EXR channels as half instead of float
};

// Writes an image a band of rows at a time (targets too large to hold
// whole), into a temporary file (kiln/core/atomic_file.h) that commit()
// publishes, atomically and durably; never committed, it is removed.
// `alpha` false writes PNG as RGB (the caller knows the image is opaque).
class ImageRowWriter {
 public:
  ImageRowWriter(const std::filesystem::path& path, int width, int height, bool alpha,
                 const ImageWriteOptions& options = {});
  ~ImageRowWriter();
  ImageRowWriter(const ImageRowWriter&) = delete;
  ImageRowWriter& operator=(const ImageRowWriter&) = delete;
  // The next rows.height rows, top to bottom; rows.width is the image's.
  void write(const RgbaImage& rows);
  // Completes the temporary file (every row must have been written).
  void close();
  // close(), then publishes the file under its name (see AtomicFile::commit).
  void commit(bool syncFolder = true);
  const std::filesystem::path& path() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Pixel values are written as they are (no colour-space conversion); NaN or
// out-of-range values must be removed before (finish does). Throws IoError
// naming the path, InvalidArgument for an unknown extension.
void writeImage(const std::filesystem::path& path, const RgbaImage& image, const ImageWriteOptions& options = {});
// The same, complete in its temporary but not yet published: for writers
// that publish several files together (a finish item) or none.
std::unique_ptr<ImageRowWriter> writeImageUncommitted(const std::filesystem::path& path, const RgbaImage& image,
                                                      const ImageWriteOptions& options = {});

// Reads an image back as premultiplied float RGBA (alpha 1 when the file has
// none): PNG and PPM here, any other format through the OpenImageIO module.
RgbaImage readImage(const std::filesystem::path& path);
// The same through OpenImageIO whatever the format: a second, independent
// decoder for tests of kiln's own PNG and PPM codecs.
RgbaImage readImageWithOpenImageIO(const std::filesystem::path& path);

}  // namespace kiln::formats
