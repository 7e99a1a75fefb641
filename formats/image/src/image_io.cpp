// SPDX-License-Identifier: Apache-2.0
#include "kiln/formats/image_io.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>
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

// Channels to store, interleaved: floats as they are (EXR, premultiplied) or
// rounded to nearest integers of T, straight when `straight` (PNG).
template <typename T>
std::vector<T> interleave(const RgbaImage& image, int channels, bool straight) {
  std::vector<T> out(image.pixels.size() * static_cast<std::size_t>(channels));
  const auto store = [](float v) -> T {
    if constexpr (std::is_floating_point_v<T>) {
      return v;
    } else {
      constexpr float top = static_cast<float>(std::numeric_limits<T>::max());
      return static_cast<T>(std::lround(std::clamp(v, 0.0f, 1.0f) * top));
    }
  };
  for (std::size_t i = 0; i < image.pixels.size(); ++i) {
    PremultipliedRgba p = image.pixels[i];
    if (straight && channels == 4) {
      if (p.a > 0) p = {p.r / p.a, p.g / p.a, p.b / p.a, p.a};
      else p = {};
    }
    T* o = out.data() + i * static_cast<std::size_t>(channels);
    o[0] = store(p.r);
    o[1] = store(p.g);
    o[2] = store(p.b);
    if (channels == 4) o[3] = store(p.a);
  }
  return out;
}

}  // namespace

std::string imageLibraryVersion() { return std::string("OpenImageIO ") + OIIO_VERSION_STRING; }

const std::vector<std::string>& imageExtensions() {
  static const std::vector<std::string> extensions{"png", "ppm", "exr"};
  return extensions;
}

void writeImage(const fs::path& path, const RgbaImage& image, const ImageWriteOptions& options) {
  const std::string ext = extensionOf(path);
  if (std::find(imageExtensions().begin(), imageExtensions().end(), ext) == imageExtensions().end())
    throw InvalidArgument(fmt::format("{}: unknown image extension '{}'; expected png, ppm or exr", path.string(), ext));
  if (image.width < 1 || image.height < 1 || image.pixels.size() != static_cast<std::size_t>(image.width) * image.height)
    throw InvalidArgument(fmt::format("{}: image is {}x{} with {} pixels", path.string(), image.width, image.height,
                                      image.pixels.size()));

  if (options.pngBits != 8 && options.pngBits != 16)
    throw InvalidArgument(fmt::format("{}: PNG depth {} bits; expected 8 or 16", path.string(), options.pngBits));
  // PPM has no alpha: its RGB is the premultiplied colour, i.e. the image over black.
  const int channels = (ext == "ppm" || (ext == "png" && opaque(image))) ? 3 : 4;
  const bool wide = ext == "png" && options.pngBits == 16;
  const OIIO::TypeDesc stored = ext == "exr" ? (options.exrHalf ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::FLOAT)
                                : wide       ? OIIO::TypeDesc::UINT16
                                             : OIIO::TypeDesc::UINT8;
  OIIO::ImageSpec spec(image.width, image.height, channels, stored);
  if (channels == 4) spec.alpha_channel = 3;
  // kiln un-premultiplies PNG itself (above), so OpenImageIO must not.
  if (ext == "png") spec.attribute("oiio:UnassociatedAlpha", 1);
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
  const bool straight = ext == "png";
  bool ok = out->open(temporary.string(), spec);
  if (ok && stored == OIIO::TypeDesc::UINT8) {
    ok = out->write_image(stored, interleave<std::uint8_t>(image, channels, straight).data());
  } else if (ok && stored == OIIO::TypeDesc::UINT16) {
    ok = out->write_image(stored, interleave<std::uint16_t>(image, channels, straight).data());
  } else if (ok) {
    ok = out->write_image(OIIO::TypeDesc::FLOAT, interleave<float>(image, channels, false).data());
  }
  ok = ok && out->close();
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
  // Straight alpha comes in as stored; kiln premultiplies it below.
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  auto in = OIIO::ImageInput::open(path.string(), &config);
  if (!in) throw IoError(fmt::format("{}: cannot open image: {}", path.string(), OIIO::geterror()));
  const OIIO::ImageSpec& spec = in->spec();
  const int channels = spec.nchannels;
  // EXR is premultiplied; formats OpenImageIO flags as unassociated (PNG) are straight.
  const bool straightAlpha = spec.get_int_attribute("oiio:UnassociatedAlpha", 0) != 0 || extensionOf(path) == "png";
  if (channels != 3 && channels != 4)
    throw FormatError(fmt::format("{}: image has {} channels; expected 3 or 4", path.string(), channels));
  std::vector<float> data(static_cast<std::size_t>(spec.width) * spec.height * channels);
  if (!in->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, data.data()))
    throw IoError(fmt::format("{}: cannot read image: {}", path.string(), in->geterror()));
  RgbaImage image(spec.width, spec.height);
  for (std::size_t i = 0; i < image.pixels.size(); ++i) {
    const float* p = data.data() + i * static_cast<std::size_t>(channels);
    const float a = channels == 4 ? p[3] : 1.0f;
    const bool associated = !straightAlpha || channels == 3;
    image.pixels[i] = associated ? PremultipliedRgba{p[0], p[1], p[2], a} : PremultipliedRgba{p[0] * a, p[1] * a, p[2] * a, a};
  }
  return image;
}

}  // namespace kiln::formats
