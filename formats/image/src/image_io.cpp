// SPDX-License-Identifier: Apache-2.0
#include "kiln/formats/image_io.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <limits>
#include <type_traits>
#include <system_error>

#include <OpenImageIO/imageio.h>
#include <fmt/format.h>
#include <unistd.h>

#include "kiln/core/atomic_file.h"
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

struct ImageRowWriter::Impl {
  explicit Impl(const fs::path& p) : path(p), file(p) {}
  fs::path path;
  AtomicFile file;
  std::string ext;
  int width = 0, height = 0, channels = 4, nextRow = 0;
  OIIO::TypeDesc stored;
  std::unique_ptr<OIIO::ImageOutput> out;
  bool closed = false, failed = false;

  [[noreturn]] void fail(const std::string& why) {
    if (out) out->close();
    out.reset();
    failed = true;
    throw IoError(fmt::format("{}: cannot write image: {}", path.string(), why));
  }
};

ImageRowWriter::ImageRowWriter(const fs::path& path, int width, int height, bool alpha,
                               const ImageWriteOptions& options)
    : impl_() {
  const std::string ext = extensionOf(path);
  if (std::find(imageExtensions().begin(), imageExtensions().end(), ext) == imageExtensions().end())
    throw InvalidArgument(fmt::format("{}: unknown image extension '{}'; expected png, ppm or exr", path.string(), ext));
  impl_ = std::make_unique<Impl>(path);
  Impl& m = *impl_;
  m.ext = ext;
  m.width = width;
  m.height = height;
  if (width < 1 || height < 1) throw InvalidArgument(fmt::format("{}: image is {}x{}", path.string(), width, height));
  if (options.pngBits != 8 && options.pngBits != 16)
    throw InvalidArgument(fmt::format("{}: PNG depth {} bits; expected 8 or 16", path.string(), options.pngBits));
  // PPM has no alpha: its RGB is the premultiplied colour, i.e. the image over black.
  m.channels = (m.ext == "ppm" || (m.ext == "png" && !alpha)) ? 3 : 4;
  const bool wide = m.ext == "png" && options.pngBits == 16;
  m.stored = m.ext == "exr" ? (options.exrHalf ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::FLOAT)
             : wide         ? OIIO::TypeDesc::UINT16
                            : OIIO::TypeDesc::UINT8;
  OIIO::ImageSpec spec(width, height, m.channels, m.stored);
  if (m.channels == 4) spec.alpha_channel = 3;
  // kiln un-premultiplies PNG itself, so OpenImageIO must not.
  if (m.ext == "png") spec.attribute("oiio:UnassociatedAlpha", 1);
  if (m.ext == "exr") spec.attribute("compression", "zip");
  spec.attribute("Software", "kiln");

  m.out = OIIO::ImageOutput::create(m.ext);
  if (!m.out) throw IoError(fmt::format("{}: OpenImageIO has no '{}' writer: {}", path.string(), m.ext, OIIO::geterror()));
  if (!m.out->open(m.file.temporaryPath().string(), spec)) m.fail(m.out->geterror());
}

// Never committed: the AtomicFile removes the temporary, nothing appears
// under the final name.
ImageRowWriter::~ImageRowWriter() {
  if (impl_ && impl_->out) impl_->out->close();
}

const fs::path& ImageRowWriter::path() const { return impl_->path; }

void ImageRowWriter::write(const RgbaImage& rows) {
  Impl& m = *impl_;
  if (m.closed || m.failed) throw InvalidArgument(fmt::format("{}: rows written after close", m.path.string()));
  if (rows.width != m.width || rows.height < 1 || m.nextRow + rows.height > m.height ||
      rows.pixels.size() != static_cast<std::size_t>(rows.width) * rows.height)
    throw InvalidArgument(fmt::format("{}: {}x{} rows at row {} do not fit the {}x{} image", m.path.string(), rows.width,
                                      rows.height, m.nextRow, m.width, m.height));
  const bool straight = m.ext == "png";
  const int y0 = m.nextRow, y1 = m.nextRow + rows.height;
  bool ok;
  if (m.stored == OIIO::TypeDesc::UINT8)
    ok = m.out->write_scanlines(y0, y1, 0, m.stored, interleave<std::uint8_t>(rows, m.channels, straight).data());
  else if (m.stored == OIIO::TypeDesc::UINT16)
    ok = m.out->write_scanlines(y0, y1, 0, m.stored, interleave<std::uint16_t>(rows, m.channels, straight).data());
  else
    ok = m.out->write_scanlines(y0, y1, 0, OIIO::TypeDesc::FLOAT, interleave<float>(rows, m.channels, false).data());
  if (!ok) m.fail(m.out->geterror());
  m.nextRow = y1;
}

void ImageRowWriter::close() {
  Impl& m = *impl_;
  if (m.closed) return;
  if (m.failed) throw IoError(fmt::format("{}: cannot close an image whose write failed", m.path.string()));
  if (m.nextRow != m.height) m.fail(fmt::format("closed after {} of {} rows", m.nextRow, m.height));
  if (!m.out->close()) m.fail(m.out->geterror());
  m.out.reset();
  m.closed = true;
}

void ImageRowWriter::commit(bool syncFolder) {
  close();
  impl_->file.commit(syncFolder);
}

std::unique_ptr<ImageRowWriter> writeImageUncommitted(const fs::path& path, const RgbaImage& image,
                                                      const ImageWriteOptions& options) {
  if (image.width < 1 || image.height < 1 || image.pixels.size() != static_cast<std::size_t>(image.width) * image.height)
    throw InvalidArgument(fmt::format("{}: image is {}x{} with {} pixels", path.string(), image.width, image.height,
                                      image.pixels.size()));
  auto writer = std::make_unique<ImageRowWriter>(path, image.width, image.height, !opaque(image), options);
  writer->write(image);
  writer->close();
  return writer;
}

void writeImage(const fs::path& path, const RgbaImage& image, const ImageWriteOptions& options) {
  writeImageUncommitted(path, image, options)->commit();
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
