// SPDX-License-Identifier: Apache-2.0
// The image codecs behind image_io.h, one per format: PNG through lodepng
// and libdeflate (whole images) or libspng (rows in bands, and reading), PPM written and read here
// (a header and bytes), EXR and any other format through OpenImageIO in a
// module loaded on first use (it pulls some 260 shared libraries, so the
// programs that never write EXR never load it).
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "kiln/core/partial_plane.h"
#include "kiln/formats/image_io.h"

namespace kiln::formats::detail {

// Rows of an image in the stored layout, top to bottom.
class RowEncoder {
 public:
  virtual ~RowEncoder() = default;
  // `rows` are premultiplied float; the encoder stores them its way.
  virtual void write(const RgbaImage& rows) = 0;
  // Finishes the file (all rows written). Throws IoError.
  virtual void close() = 0;
};

struct EncoderSpec {
  std::filesystem::path path;  // the temporary to write
  std::string shownPath;       // the name errors give
  int width = 0, height = 0;
  bool alpha = true;           // PNG: RGBA (straight) or RGB
  ImageWriteOptions options;
};

std::unique_ptr<RowEncoder> pngEncoder(const EncoderSpec& spec);
std::unique_ptr<RowEncoder> ppmEncoder(const EncoderSpec& spec);
std::unique_ptr<RowEncoder> moduleEncoder(const EncoderSpec& spec, const std::string& extension);

RgbaImage readPng(const std::filesystem::path& path);
RgbaImage readPpm(const std::filesystem::path& path);
RgbaImage readWithModule(const std::filesystem::path& path);

// "lodepng X with libdeflate Y, libspng Z": what writes and reads PNG.
std::string pngLibraryVersions();
// "OpenImageIO X.Y.Z", loading the module; or why it cannot be loaded.
std::string moduleVersion();

struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f) std::fclose(f);
  }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

// Flushes and closes a file the encoder wrote: nullptr, or what went wrong.
inline const char* closeWritten(File& file) {
  std::FILE* f = file.release();
  const bool flushed = std::fflush(f) == 0 && !std::ferror(f);
  const bool closed = std::fclose(f) == 0;
  return !flushed ? "write failed (disk full?)" : !closed ? "close failed" : nullptr;
}

// Rounds to nearest of [0, top] (PNG, PPM).
inline std::uint16_t quantize(float v, float top) {
  const float c = v > 0 ? (v < 1 ? v : 1.0f) : 0.0f;  // NaN: 0
  return static_cast<std::uint16_t>(c * top + 0.5f);
}

// One row of 8-bit pixels: RGB of the premultiplied colour (opaque images,
// PPM), or with `alpha` straight RGBA (the colour divided by alpha in float,
// so faint pixels keep their colour), each channel rounded by quantize().
// packRow8Scalar is the reference the vector path must match byte for byte.
void packRow8(const PremultipliedRgba* in, std::size_t n, bool alpha, std::uint8_t* out);
void packRow8Scalar(const PremultipliedRgba* in, std::size_t n, bool alpha, std::uint8_t* out);
// The same in 16 bits per channel (16-bit PNG), host-endian.
void packRow16(const PremultipliedRgba* in, std::size_t n, bool alpha, std::uint16_t* out);

}  // namespace kiln::formats::detail
