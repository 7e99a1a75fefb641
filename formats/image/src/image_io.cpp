// SPDX-License-Identifier: Apache-2.0
// Dispatch by extension to the codecs (codecs.h); the atomic, durable
// publication every image gets.
#include "kiln/formats/image_io.h"

#include <algorithm>

#include <fmt/format.h>

#include "codecs.h"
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

}  // namespace

std::string imageLibraryVersion() {
  return fmt::format("{}; EXR: {} (loaded on demand)", detail::pngLibraryVersions(), detail::moduleVersion());
}

const std::vector<std::string>& imageExtensions() {
  static const std::vector<std::string> extensions{"png", "ppm", "exr"};
  return extensions;
}

struct ImageRowWriter::Impl {
  explicit Impl(const fs::path& p) : path(p), file(p) {}
  fs::path path;
  AtomicFile file;
  int width = 0, height = 0, nextRow = 0;
  std::unique_ptr<detail::RowEncoder> encoder;
  bool closed = false, failed = false;
};

ImageRowWriter::ImageRowWriter(const fs::path& path, int width, int height, bool alpha,
                               const ImageWriteOptions& options)
    : impl_() {
  const std::string ext = extensionOf(path);
  if (std::find(imageExtensions().begin(), imageExtensions().end(), ext) == imageExtensions().end())
    throw InvalidArgument(fmt::format("{}: unknown image extension '{}'; expected png, ppm or exr", path.string(), ext));
  if (width < 1 || height < 1) throw InvalidArgument(fmt::format("{}: image is {}x{}", path.string(), width, height));
  if (options.pngBits != 8 && options.pngBits != 16)
    throw InvalidArgument(fmt::format("{}: PNG depth {} bits; expected 8 or 16", path.string(), options.pngBits));
  if (options.pngCompression < 0 || options.pngCompression > 9)
    throw InvalidArgument(fmt::format("{}: PNG compression {}; expected 0 (none) .. 9 (smallest)", path.string(),
                                      options.pngCompression));
  impl_ = std::make_unique<Impl>(path);
  Impl& m = *impl_;
  m.width = width;
  m.height = height;
  const detail::EncoderSpec spec{m.file.temporaryPath(), path.string(), width, height, alpha, options};
  if (ext == "png") m.encoder = detail::pngEncoder(spec);
  else if (ext == "ppm") m.encoder = detail::ppmEncoder(spec);
  else m.encoder = detail::moduleEncoder(spec, ext);
}

// Never committed: the AtomicFile removes the temporary, nothing appears
// under the final name.
ImageRowWriter::~ImageRowWriter() = default;

const fs::path& ImageRowWriter::path() const { return impl_->path; }

void ImageRowWriter::write(const RgbaImage& rows) {
  Impl& m = *impl_;
  if (m.closed || m.failed) throw InvalidArgument(fmt::format("{}: rows written after close", m.path.string()));
  if (rows.width != m.width || rows.height < 1 || m.nextRow + rows.height > m.height ||
      rows.pixels.size() != static_cast<std::size_t>(rows.width) * rows.height)
    throw InvalidArgument(fmt::format("{}: {}x{} rows at row {} do not fit the {}x{} image", m.path.string(), rows.width,
                                      rows.height, m.nextRow, m.width, m.height));
  try {
    m.encoder->write(rows);
  } catch (...) {
    m.failed = true;
    throw;
  }
  m.nextRow += rows.height;
}

void ImageRowWriter::close() {
  Impl& m = *impl_;
  if (m.closed) return;
  if (m.failed) throw IoError(fmt::format("{}: cannot close an image whose write failed", m.path.string()));
  if (m.nextRow != m.height) {
    m.failed = true;
    throw IoError(fmt::format("{}: cannot write image: closed after {} of {} rows", m.path.string(), m.nextRow, m.height));
  }
  try {
    m.encoder->close();
  } catch (...) {
    m.failed = true;
    throw;
  }
  m.encoder.reset();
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
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw IoError(fmt::format("{}: cannot open image: no such file", path.string()));
  const std::string ext = extensionOf(path);
  if (ext == "png") return detail::readPng(path);
  if (ext == "ppm") return detail::readPpm(path);
  return detail::readWithModule(path);  // EXR and anything OpenImageIO reads
}

RgbaImage readImageWithOpenImageIO(const fs::path& path) { return detail::readWithModule(path); }

}  // namespace kiln::formats
