// SPDX-License-Identifier: Apache-2.0
#include "kiln/formats/image_io.h"

#include <algorithm>
#include <system_error>

#include <OpenImageIO/imageio.h>
#include <fmt/format.h>
#include <unistd.h>

#include "kiln/core/error.h"

namespace kiln::formats {
namespace {

namespace fs = std::filesystem;

std::string extensionOf(const fs::path& path) {
  std::string ext = path.extension().string();
  if (!ext.empty()) ext.erase(0, 1);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

bool opaque(const RgbaImage& image) {
  return std::all_of(image.pixels.begin(), image.pixels.end(), [](const PremultipliedRgba& p) { return p.a >= 1.0f; });
}

// Channels to store, as interleaved floats.
std::vector<float> interleave(const RgbaImage& image, int channels) {
  std::vector<float> out(image.pixels.size() * static_cast<std::size_t>(channels));
  for (std::size_t i = 0; i < image.pixels.size(); ++i) {
    const PremultipliedRgba& p = image.pixels[i];
    float* o = out.data() + i * static_cast<std::size_t>(channels);
    o[0] = p.r;
    o[1] = p.g;
    o[2] = p.b;
    if (channels == 4) o[3] = p.a;
  }
  return out;
}

}  // namespace

std::string imageLibraryVersion() { return std::string("OpenImageIO ") + OIIO_VERSION_STRING; }

const std::vector<std::string>& imageExtensions() {
  static const std::vector<std::string> extensions{"png", "ppm", "exr"};
  return extensions;
}

void writeImage(const fs::path& path, const RgbaImage& image) {
  const std::string ext = extensionOf(path);
  if (std::find(imageExtensions().begin(), imageExtensions().end(), ext) == imageExtensions().end())
    throw InvalidArgument(fmt::format("{}: unknown image extension '{}'; expected png, ppm or exr", path.string(), ext));
  if (image.width < 1 || image.height < 1 || image.pixels.size() != static_cast<std::size_t>(image.width) * image.height)
    throw InvalidArgument(fmt::format("{}: image is {}x{} with {} pixels", path.string(), image.width, image.height,
                                      image.pixels.size()));

  // PPM has no alpha: its RGB is the premultiplied colour, i.e. the image over black.
  const int channels = (ext == "ppm" || (ext == "png" && opaque(image))) ? 3 : 4;
  OIIO::ImageSpec spec(image.width, image.height, channels, ext == "exr" ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::UINT8);
  if (channels == 4) spec.alpha_channel = 3;
  if (ext == "exr") spec.attribute("compression", "zip");
  spec.attribute("Software", "kiln");

  std::error_code ec;
  if (path.has_parent_path()) {
    fs::create_directories(path.parent_path(), ec);
    if (ec) throw IoError(fmt::format("{}: cannot create folder: {}", path.parent_path().string(), ec.message()));
  }
  const fs::path temporary = path.parent_path() / fmt::format(".{}.tmp{}", path.filename().string(), ::getpid());
  auto out = OIIO::ImageOutput::create(ext);
  if (!out) throw IoError(fmt::format("{}: OpenImageIO has no '{}' writer: {}", path.string(), ext, OIIO::geterror()));
  const std::vector<float> data = interleave(image, channels);
  const bool ok = out->open(temporary.string(), spec) && out->write_image(OIIO::TypeDesc::FLOAT, data.data()) &&
                  out->close();
  if (!ok) {
    const std::string why = out->geterror();
    fs::remove(temporary, ec);
    throw IoError(fmt::format("{}: cannot write image: {}", path.string(), why));
  }
  fs::rename(temporary, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw IoError(fmt::format("{}: cannot rename the temporary image into place: {}", path.string(), ec.message()));
  }
}

RgbaImage readImage(const fs::path& path) {
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) throw IoError(fmt::format("{}: cannot open image: {}", path.string(), OIIO::geterror()));
  const OIIO::ImageSpec& spec = in->spec();
  const int channels = spec.nchannels;
  if (channels != 3 && channels != 4)
    throw FormatError(fmt::format("{}: image has {} channels; expected 3 or 4", path.string(), channels));
  std::vector<float> data(static_cast<std::size_t>(spec.width) * spec.height * channels);
  if (!in->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, data.data()))
    throw IoError(fmt::format("{}: cannot read image: {}", path.string(), in->geterror()));
  RgbaImage image(spec.width, spec.height);
  for (std::size_t i = 0; i < image.pixels.size(); ++i) {
    const float* p = data.data() + i * static_cast<std::size_t>(channels);
    image.pixels[i] = {p[0], p[1], p[2], channels == 4 ? p[3] : 1.0f};
  }
  return image;
}

}  // namespace kiln::formats
