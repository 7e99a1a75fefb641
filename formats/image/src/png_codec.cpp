// SPDX-License-Identifier: Apache-2.0
// PNG through libspng: rows encoded as they come (progressive), straight
// alpha divided out in float before rounding; 16-bit samples are handed
// over and taken back in host order (libspng swaps them to PNG's).
#include <spng.h>

#include <cstring>

#include <fmt/format.h>

#include "codecs.h"
#include "kiln/core/error.h"

namespace kiln::formats::detail {
namespace {

struct ContextFree {
  void operator()(spng_ctx* c) const { spng_ctx_free(c); }
};
using Context = std::unique_ptr<spng_ctx, ContextFree>;

class PngEncoder final : public RowEncoder {
 public:
  explicit PngEncoder(const EncoderSpec& s) : spec_(s), channels_(s.alpha ? 4 : 3), wide_(s.options.pngBits == 16) {
    file_.reset(std::fopen(s.path.c_str(), "wb"));
    if (!file_) fail("cannot create the file");
    ctx_.reset(spng_ctx_new(SPNG_CTX_ENCODER));
    if (!ctx_) fail("out of memory");
    check(spng_set_png_file(ctx_.get(), file_.get()));
    spng_ihdr ihdr{};
    ihdr.width = static_cast<std::uint32_t>(s.width);
    ihdr.height = static_cast<std::uint32_t>(s.height);
    ihdr.bit_depth = static_cast<std::uint8_t>(wide_ ? 16 : 8);
    ihdr.color_type = s.alpha ? SPNG_COLOR_TYPE_TRUECOLOR_ALPHA : SPNG_COLOR_TYPE_TRUECOLOR;
    check(spng_set_ihdr(ctx_.get(), &ihdr));
    check(spng_set_option(ctx_.get(), SPNG_IMG_COMPRESSION_LEVEL, s.options.pngCompression));
    // At the fast levels, the UP filter alone: on kiln's images (smooth
    // volumes, flat backgrounds) it is 1.6x faster than choosing between SUB
    // and UP per row and gives smaller files (measured on the demo's frames:
    // 21 vs 33 ms, 304 vs 305 KB per megapixel image at level 1).
    if (s.options.pngCompression <= 2)
      check(spng_set_option(ctx_.get(), SPNG_FILTER_CHOICE, SPNG_FILTER_CHOICE_UP));
    check(spng_encode_image(ctx_.get(), nullptr, 0, SPNG_FMT_PNG, SPNG_ENCODE_PROGRESSIVE | SPNG_ENCODE_FINALIZE));
    row_.resize(static_cast<std::size_t>(s.width) * static_cast<std::size_t>(channels_) * (wide_ ? 2 : 1));
  }

  void write(const RgbaImage& rows) override {
    for (int y = 0; y < rows.height; ++y) {
      const PremultipliedRgba* in = &rows.at(0, y);
      const auto n = static_cast<std::size_t>(rows.width);
      // libspng takes 16-bit words host-endian and stores them big-endian.
      if (wide_) packRow16(in, n, channels_ == 4, reinterpret_cast<std::uint16_t*>(row_.data()));
      else packRow8(in, n, channels_ == 4, row_.data());
      const int rc = spng_encode_row(ctx_.get(), row_.data(), row_.size());
      if (rc != 0 && rc != SPNG_EOI) fail(spng_strerror(rc));
    }
  }

  void close() override {
    ctx_.reset();  // the last row finalized the stream
    if (const char* problem = closeWritten(file_)) fail(problem);
  }

 private:
  [[noreturn]] void fail(const std::string& why) const {
    throw IoError(fmt::format("{}: cannot write PNG: {}", spec_.shownPath, why));
  }
  void check(int rc) const {
    if (rc != 0) fail(spng_strerror(rc));
  }

  EncoderSpec spec_;
  int channels_;
  bool wide_;
  File file_;
  Context ctx_;
  std::vector<std::uint8_t> row_;
};

}  // namespace

std::unique_ptr<RowEncoder> pngEncoder(const EncoderSpec& spec) { return std::make_unique<PngEncoder>(spec); }

RgbaImage readPng(const std::filesystem::path& path) {
  const auto fail = [&](const std::string& why) -> RgbaImage {
    throw IoError(fmt::format("{}: cannot read PNG: {}", path.string(), why));
  };
  File file(std::fopen(path.c_str(), "rb"));
  if (!file) return fail("cannot open the file");
  Context ctx(spng_ctx_new(0));
  if (!ctx) return fail("out of memory");
  spng_set_crc_action(ctx.get(), SPNG_CRC_ERROR, SPNG_CRC_ERROR);
  if (int rc = spng_set_png_file(ctx.get(), file.get())) return fail(spng_strerror(rc));
  spng_ihdr ihdr{};
  if (int rc = spng_get_ihdr(ctx.get(), &ihdr)) return fail(spng_strerror(rc));
  const bool wide = ihdr.bit_depth == 16;
  const int format = wide ? SPNG_FMT_RGBA16 : SPNG_FMT_RGBA8;
  std::size_t size = 0;
  if (int rc = spng_decoded_image_size(ctx.get(), format, &size)) return fail(spng_strerror(rc));
  std::vector<std::uint8_t> data(size);
  if (int rc = spng_decode_image(ctx.get(), data.data(), size, format, SPNG_DECODE_TRNS)) return fail(spng_strerror(rc));
  RgbaImage image(static_cast<int>(ihdr.width), static_cast<int>(ihdr.height));
  for (std::size_t i = 0; i < image.pixels.size(); ++i) {
    float c[4];
    for (int k = 0; k < 4; ++k) {
      if (wide) {
        std::uint16_t v;
        std::memcpy(&v, data.data() + (4 * i + static_cast<std::size_t>(k)) * 2, 2);  // host-endian
        c[k] = v / 65535.0f;
      } else {
        c[k] = data[4 * i + static_cast<std::size_t>(k)] / 255.0f;
      }
    }
    image.pixels[i] = {c[0] * c[3], c[1] * c[3], c[2] * c[3], c[3]};  // PNG alpha is straight
  }
  return image;
}

std::string spngVersion() { return fmt::format("libspng {}.{}.{}", SPNG_VERSION_MAJOR, SPNG_VERSION_MINOR, SPNG_VERSION_PATCH); }

}  // namespace kiln::formats::detail
