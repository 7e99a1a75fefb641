// SPDX-License-Identifier: Apache-2.0
// PNG. A whole image handed over at once (every finished frame) is encoded
// by lodepng, its zlib stream compressed by libdeflate: at level 1 on the
// demo's megapixel frames 21 against libspng's 35 ms, and a quarter smaller
// (202 against 261 KB), the same pixels. Rows handed over in bands (a view
// finished a band at a time, to bound memory) stream through libspng, which
// holds no more than a row; libdeflate compresses only whole buffers.
// Straight alpha is divided out in float before rounding (packRow8/16).
#include <libdeflate.h>
#include <lodepng.h>
#include <spng.h>

#include <array>
#include <cerrno>
#include <cstdlib>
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

// One compressor per thread and level, kept: a finish writes thousands of frames.
libdeflate_compressor* compressorFor(int level) {
  struct Free {
    void operator()(libdeflate_compressor* c) const { libdeflate_free_compressor(c); }
  };
  thread_local std::array<std::unique_ptr<libdeflate_compressor, Free>, 10> compressors;
  auto& c = compressors.at(static_cast<std::size_t>(level));
  if (!c) c.reset(libdeflate_alloc_compressor(level));
  return c.get();
}

// lodepng's zlib hook: the whole filtered image in, a zlib stream out, in
// memory lodepng releases with free() whether or not this succeeds.
unsigned zlibByLibdeflate(unsigned char** out, std::size_t* outSize, const unsigned char* in, std::size_t inSize,
                          const LodePNGCompressSettings* settings) {
  libdeflate_compressor* c = compressorFor(*static_cast<const int*>(settings->custom_context));
  if (!c) return 1;
  const std::size_t bound = libdeflate_zlib_compress_bound(c, inSize);
  *out = static_cast<unsigned char*>(std::malloc(bound));
  if (!*out) return 1;
  *outSize = libdeflate_zlib_compress(c, in, inSize, *out, bound);
  return *outSize == 0 ? 1 : 0;
}

class PngEncoder final : public RowEncoder {
 public:
  explicit PngEncoder(const EncoderSpec& s) : spec_(s), channels_(s.alpha ? 4 : 3), wide_(s.options.pngBits == 16) {
    file_.reset(std::fopen(s.path.c_str(), "wb"));
    if (!file_) fail("cannot create the file");
  }

  void write(const RgbaImage& rows) override {
    if (whole_) fail("rows handed over after the whole image");
    if (!ctx_ && rows.height == spec_.height) return encodeWhole(rows);
    if (!ctx_) startStreaming();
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
  std::size_t rowBytes() const {
    return static_cast<std::size_t>(spec_.width) * static_cast<std::size_t>(channels_) * (wide_ ? 2 : 1);
  }

  void encodeWhole(const RgbaImage& image) {
    whole_ = true;
    const auto n = static_cast<std::size_t>(image.width);
    std::vector<std::uint8_t> packed(rowBytes() * static_cast<std::size_t>(image.height));
    for (int y = 0; y < image.height; ++y) {
      std::uint8_t* row = packed.data() + rowBytes() * static_cast<std::size_t>(y);
      if (!wide_) {
        packRow8(&image.at(0, y), n, channels_ == 4, row);
        continue;
      }
      auto* words = reinterpret_cast<std::uint16_t*>(row);
      packRow16(&image.at(0, y), n, channels_ == 4, words);
      for (std::size_t i = 0; i < n * static_cast<std::size_t>(channels_); ++i) {  // lodepng takes PNG's byte order
        const std::uint16_t w = words[i];
        row[2 * i] = static_cast<std::uint8_t>(w >> 8), row[2 * i + 1] = static_cast<std::uint8_t>(w & 0xff);
      }
    }
    LodePNGState state;
    lodepng_state_init(&state);
    const LodePNGColorType type = channels_ == 4 ? LCT_RGBA : LCT_RGB;
    const unsigned bits = wide_ ? 16 : 8;
    state.info_raw.colortype = state.info_png.color.colortype = type;
    state.info_raw.bitdepth = state.info_png.color.bitdepth = bits;
    state.encoder.auto_convert = 0;  // the stored type is the one asked for
    // At the fast levels, the UP filter alone, as for libspng (below).
    state.encoder.filter_strategy = spec_.options.pngCompression <= 2 ? LFS_TWO : LFS_MINSUM;
    int level = spec_.options.pngCompression;
    state.encoder.zlibsettings.custom_zlib = zlibByLibdeflate;
    state.encoder.zlibsettings.custom_context = &level;
    unsigned char* png = nullptr;
    std::size_t size = 0;
    const unsigned error = lodepng_encode(&png, &size, packed.data(), static_cast<unsigned>(spec_.width),
                                          static_cast<unsigned>(spec_.height), &state);
    const std::unique_ptr<unsigned char, decltype(&std::free)> owned(png, &std::free);
    lodepng_state_cleanup(&state);
    if (error) fail(lodepng_error_text(error));
    if (std::fwrite(png, 1, size, file_.get()) != size) fail(std::strerror(errno));
  }

  void startStreaming() {
    ctx_.reset(spng_ctx_new(SPNG_CTX_ENCODER));
    if (!ctx_) fail("out of memory");
    check(spng_set_png_file(ctx_.get(), file_.get()));
    spng_ihdr ihdr{};
    ihdr.width = static_cast<std::uint32_t>(spec_.width);
    ihdr.height = static_cast<std::uint32_t>(spec_.height);
    ihdr.bit_depth = static_cast<std::uint8_t>(wide_ ? 16 : 8);
    ihdr.color_type = channels_ == 4 ? SPNG_COLOR_TYPE_TRUECOLOR_ALPHA : SPNG_COLOR_TYPE_TRUECOLOR;
    check(spng_set_ihdr(ctx_.get(), &ihdr));
    check(spng_set_option(ctx_.get(), SPNG_IMG_COMPRESSION_LEVEL, spec_.options.pngCompression));
    // At the fast levels, the UP filter alone: on kiln's images (smooth
    // volumes, flat backgrounds) it is 1.6x faster than choosing between SUB
    // and UP per row and gives smaller files (measured on the demo's frames:
    // 21 vs 33 ms, 304 vs 305 KB per megapixel image at level 1).
    if (spec_.options.pngCompression <= 2)
      check(spng_set_option(ctx_.get(), SPNG_FILTER_CHOICE, SPNG_FILTER_CHOICE_UP));
    check(spng_encode_image(ctx_.get(), nullptr, 0, SPNG_FMT_PNG, SPNG_ENCODE_PROGRESSIVE | SPNG_ENCODE_FINALIZE));
    row_.resize(rowBytes());
  }

  [[noreturn]] void fail(const std::string& why) const {
    throw IoError(fmt::format("{}: cannot write PNG: {}", spec_.shownPath, why));
  }
  void check(int rc) const {
    if (rc != 0) fail(spng_strerror(rc));
  }

  EncoderSpec spec_;
  int channels_;
  bool wide_;
  bool whole_ = false;  // encoded at once (lodepng); else streamed (ctx_)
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

std::string pngLibraryVersions() {
  return fmt::format("lodepng {} with libdeflate {}, libspng {}.{}.{}", LODEPNG_VERSION_STRING, LIBDEFLATE_VERSION_STRING,
                     SPNG_VERSION_MAJOR, SPNG_VERSION_MINOR, SPNG_VERSION_PATCH);
}

}  // namespace kiln::formats::detail
