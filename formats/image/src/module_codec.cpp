// SPDX-License-Identifier: Apache-2.0
// EXR and other formats through kiln-image-oiio.so, loaded on first use:
// beside the running program (bin/, libexec/kiln/), or where the build
// tree made it.
#include <mutex>

#include <fmt/format.h>

#include "codecs.h"
#include "kiln/core/error.h"
#include "kiln/core/module_loader.h"
#include "oiio_module.h"

namespace kiln::formats::detail {
namespace {

namespace fs = std::filesystem;

struct Module {
  decltype(&kiln_oiio_version) version = nullptr;
  decltype(&kiln_oiio_writer_open) open = nullptr;
  decltype(&kiln_oiio_writer_rows) rows = nullptr;
  decltype(&kiln_oiio_writer_close) close = nullptr;
  decltype(&kiln_oiio_read) read = nullptr;
  decltype(&kiln_oiio_free) release = nullptr;
  std::string failure;  // why it could not be loaded
};

const Module& module() {
  static Module m;
  static std::once_flag once;
  std::call_once(once, [] {
    void* h = loadKilnModule({KILN_IMAGE_MODULE_NAME, "KILN_IMAGE_MODULE", KILN_IMAGE_MODULE_BUILD_PATH, "kiln_oiio_abi",
                              KILN_OIIO_MODULE_ABI},
                             m.failure);
    if (!h) {
      m.failure = "OpenImageIO: " + m.failure;
      return;
    }
    const auto symbol = [&](auto& f, const char* name) { f = reinterpret_cast<std::decay_t<decltype(f)>>(moduleSymbol(h, name)); };
    symbol(m.version, "kiln_oiio_version");
    symbol(m.open, "kiln_oiio_writer_open");
    symbol(m.rows, "kiln_oiio_writer_rows");
    symbol(m.close, "kiln_oiio_writer_close");
    symbol(m.read, "kiln_oiio_read");
    symbol(m.release, "kiln_oiio_free");
    if (!m.version || !m.open || !m.rows || !m.close || !m.read || !m.release)
      m.failure = "OpenImageIO: the module " KILN_IMAGE_MODULE_NAME " lacks one of its functions (a different build?)";
  });
  if (!m.failure.empty()) throw IoError(m.failure);
  return m;
}

class ModuleEncoder final : public RowEncoder {
 public:
  ModuleEncoder(const EncoderSpec& s, const std::string& extension) : spec_(s), m_(module()) {
    char error[512] = {};
    if (m_.open(s.path.c_str(), extension.c_str(), s.width, s.height, 4, s.options.exrHalf ? 1 : 0, &writer_, error,
                sizeof error) != 0)
      throw IoError(fmt::format("{}: cannot write image: {}", spec_.shownPath, error));
  }
  ~ModuleEncoder() override {
    if (writer_) {
      char error[512];
      m_.close(writer_, error, sizeof error);
    }
  }

  void write(const RgbaImage& rows) override {
    // EXR stores premultiplied float RGBA: as kiln holds it.
    char error[512] = {};
    if (m_.rows(writer_, y_, y_ + rows.height, &rows.pixels.front().r, error, sizeof error) != 0)
      throw IoError(fmt::format("{}: cannot write image: {}", spec_.shownPath, error));
    y_ += rows.height;
  }

  void close() override {
    char error[512] = {};
    void* w = writer_;
    writer_ = nullptr;
    if (m_.close(w, error, sizeof error) != 0) throw IoError(fmt::format("{}: cannot write image: {}", spec_.shownPath, error));
  }

 private:
  EncoderSpec spec_;
  const Module& m_;
  void* writer_ = nullptr;
  int y_ = 0;
};

}  // namespace

std::unique_ptr<RowEncoder> moduleEncoder(const EncoderSpec& spec, const std::string& extension) {
  return std::make_unique<ModuleEncoder>(spec, extension);
}

RgbaImage readWithModule(const fs::path& path) {
  const Module& m = module();
  int width = 0, height = 0, channels = 0, straight = 0;
  float* data = nullptr;
  char error[512] = {};
  if (m.read(path.c_str(), &width, &height, &channels, &straight, &data, error, sizeof error) != 0)
    throw IoError(fmt::format("{}: cannot read image: {}", path.string(), error));
  std::unique_ptr<float, decltype(m.release)> owned(data, m.release);
  RgbaImage image(width, height);
  for (std::size_t i = 0; i < image.pixels.size(); ++i) {
    const float* p = data + i * static_cast<std::size_t>(channels);
    const float a = channels == 4 ? p[3] : 1.0f;
    image.pixels[i] = straight && channels == 4 ? PremultipliedRgba{p[0] * a, p[1] * a, p[2] * a, a}
                                                : PremultipliedRgba{p[0], p[1], p[2], a};
  }
  return image;
}

std::string moduleVersion() {
  try {
    return module().version();
  } catch (const IoError& e) {
    return e.what();
  }
}

}  // namespace kiln::formats::detail
