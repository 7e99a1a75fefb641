// SPDX-License-Identifier: Apache-2.0
// PPM (P6, 8-bit RGB): the premultiplied colour, i.e. the image over black.
// Written through one buffer per band of rows, not a call per pixel.
#include <cctype>
#include <cstring>

#include <fmt/format.h>

#include "codecs.h"
#include "kiln/core/error.h"

namespace kiln::formats::detail {
namespace {

class PpmEncoder final : public RowEncoder {
 public:
  explicit PpmEncoder(const EncoderSpec& s) : spec_(s) {
    file_.reset(std::fopen(s.path.c_str(), "wb"));
    if (!file_) fail("cannot create the file");
    if (std::fprintf(file_.get(), "P6\n%d %d\n255\n", s.width, s.height) < 0) fail("write failed");
  }

  void write(const RgbaImage& rows) override {
    buffer_.resize(rows.pixels.size() * 3);
    packRow8(rows.pixels.data(), rows.pixels.size(), false, buffer_.data());
    if (std::fwrite(buffer_.data(), 1, buffer_.size(), file_.get()) != buffer_.size()) fail("write failed (disk full?)");
  }

  void close() override {
    if (const char* problem = closeWritten(file_)) fail(problem);
  }

 private:
  [[noreturn]] void fail(const std::string& why) const {
    throw IoError(fmt::format("{}: cannot write PPM: {}", spec_.shownPath, why));
  }

  EncoderSpec spec_;
  File file_;
  std::vector<std::uint8_t> buffer_;
};

}  // namespace

std::unique_ptr<RowEncoder> ppmEncoder(const EncoderSpec& spec) { return std::make_unique<PpmEncoder>(spec); }

RgbaImage readPpm(const std::filesystem::path& path) {
  const auto fail = [&](const std::string& why) -> RgbaImage {
    throw FormatError(fmt::format("{}: cannot read PPM: {}", path.string(), why));
  };
  const File file(std::fopen(path.c_str(), "rb"));
  if (!file) throw IoError(fmt::format("{}: cannot open image", path.string()));
  std::FILE* f = file.get();
  // Header: "P6", width, height, maxval, separated by whitespace or # comments.
  const auto next = [&]() -> long {
    int c = std::fgetc(f);
    while (c != EOF && (std::isspace(c) || c == '#')) {
      if (c == '#')
        while (c != EOF && c != '\n') c = std::fgetc(f);
      c = std::fgetc(f);
    }
    long v = 0;
    bool any = false;
    while (c != EOF && std::isdigit(c)) v = v * 10 + (c - '0'), any = true, c = std::fgetc(f);
    return any ? v : -1;
  };
  char magic[2] = {};
  if (std::fread(magic, 1, 2, f) != 2 || magic[0] != 'P' || magic[1] != '6') return fail("not a binary PPM (P6)");
  const long width = next(), height = next(), maxval = next();
  if (width < 1 || height < 1 || width > (1 << 20) || height > (1 << 20)) return fail("bad size");
  if (maxval != 255 && maxval != 65535) return fail(fmt::format("maxval {}; expected 255 or 65535", maxval));
  const std::size_t bytes = maxval == 255 ? 1 : 2;
  std::vector<std::uint8_t> data(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3 * bytes);
  if (std::fread(data.data(), 1, data.size(), f) != data.size()) return fail("truncated");
  RgbaImage image(static_cast<int>(width), static_cast<int>(height));
  for (std::size_t i = 0; i < image.pixels.size(); ++i) {
    float c[3];
    for (std::size_t k = 0; k < 3; ++k)
      c[k] = bytes == 1 ? data[3 * i + k] / 255.0f : ((data[(3 * i + k) * 2] << 8) | data[(3 * i + k) * 2 + 1]) / 65535.0f;
    image.pixels[i] = {c[0], c[1], c[2], 1.0f};
  }
  return image;
}

}  // namespace kiln::formats::detail
