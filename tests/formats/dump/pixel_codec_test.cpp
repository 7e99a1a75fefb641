// SPDX-License-Identifier: Apache-2.0
// The partial-pixel codec on its own: every precision round-trips exactly
// what its quantization keeps, for rectangles whose stored pixel counts are
// and are not multiples of the decoder's 8- and 16-pixel blocks, with empty
// tiles dropped, with and without the AVX2 path; and a non-finite half in
// the stored words is refused wherever it sits (in a block, or in the tail
// the scalar loop takes). Each codec is used as asked; damaged LZ4 is refused.
#include "kiln_test.h"

#include <random>

#include <fmt/format.h>

#include "kiln/core/half.h"
#include "pixel_codec.h"

namespace kiln::formats::detail {
namespace {

using ::testing::HasSubstr;

PartialPlane randomPartial(std::mt19937& rng, PixelRect rect) {
  PartialPlane p;
  p.rect = rect;
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  for (int y = rect.y0; y < rect.y1; ++y)
    for (int x = rect.x0; x < rect.x1; ++x) {
      // A transparent band (its tiles are dropped) and premultiplied colour elsewhere.
      const float a = (x / 16) % 3 == 1 ? 0.0f : unit(rng);
      p.pixels.push_back({a * unit(rng), a * unit(rng), a * unit(rng), a});
    }
  return p;
}

float kept(float v, PixelPrecision precision) {
  switch (precision) {
    case PixelPrecision::U8: return static_cast<float>(static_cast<int>(v * 255.0f + 0.5f)) / 255.0f;
    case PixelPrecision::U16: return static_cast<float>(static_cast<int>(v * 65535.0f + 0.5f)) / 65535.0f;
    case PixelPrecision::F16: return floatFromHalf(halfFromFloat(v));
    case PixelPrecision::F32: return v;
  }
  return v;
}

TEST(PixelCodec, EveryPrecisionRoundTripsWhatItsQuantizationKeeps) {
  for (bool withoutAvx2 : {false, true}) {
  decodeWithoutAvx2(withoutAvx2);
  std::mt19937 rng(11);
  for (PixelRect rect : {PixelRect{3, 5, 70, 41}, PixelRect{0, 0, 16, 16}, PixelRect{7, 2, 8, 3}, PixelRect{1, 1, 50, 2}})
    for (PixelPrecision precision : {PixelPrecision::U8, PixelPrecision::U16, PixelPrecision::F16, PixelPrecision::F32})
      for (PixelCompression compression : {PixelCompression::None, PixelCompression::Zstd, PixelCompression::Lz4}) {
        const PartialPlane p = randomPartial(rng, rect);
        const EncodedPixels e = encodePixels(p, precision, {compression, 1, 16});
        PartialPlane back;
        back.rect = rect;
        ASSERT_EQ(decodePixels(back, precision, 16, e.tileMask, e.tilesStored, e.rawBytes, e.compression, e.data), "");
        ASSERT_EQ(back.pixels.size(), p.pixels.size());
        for (std::size_t i = 0; i < p.pixels.size(); ++i) {
          const PremultipliedRgba& a = p.pixels[i];
          const PremultipliedRgba& b = back.pixels[i];
          ASSERT_EQ(b.r, kept(a.r, precision)) << toString(precision) << " pixel " << i;
          ASSERT_EQ(b.g, kept(a.g, precision)) << toString(precision) << " pixel " << i;
          ASSERT_EQ(b.b, kept(a.b, precision)) << toString(precision) << " pixel " << i;
          ASSERT_EQ(b.a, kept(a.a, precision)) << toString(precision) << " pixel " << i;
        }
      }
  }
  decodeWithoutAvx2(false);
}

// One row of `pixels` stored f16 pixels, uncompressed: plane r's words are
// bytes [0, pixels) (low) and [4 pixels, 5 pixels) (high).
void refuseANonFiniteHalfWhereverItSits(int pixels) {
  PartialPlane p;
  p.rect = {0, 0, pixels, 1};
  p.pixels.assign(static_cast<std::size_t>(pixels), {0.25f, 0.25f, 0.25f, 0.5f});
  const EncodedPixels e = encodePixels(p, PixelPrecision::F16, {PixelCompression::None, 1, 64});
  ASSERT_EQ(e.compression, PixelCompression::None);
  const auto count = static_cast<std::size_t>(pixels), words = count * 4;
  for (std::size_t at = 0; at < count; ++at) {
    std::vector<std::byte> data(e.data.begin(), e.data.end());
    // Pixel `at`'s red becomes +inf (0x7c00): its delta from the pixel before.
    const std::uint16_t before = at == 0 ? 0 : halfFromFloat(0.25f);
    const auto delta = static_cast<std::uint16_t>(0x7c00 - before);
    const auto next = static_cast<std::uint16_t>(halfFromFloat(0.25f) - 0x7c00);
    data[at] = static_cast<std::byte>(delta & 0xff), data[words + at] = static_cast<std::byte>(delta >> 8);
    if (at + 1 < count) data[at + 1] = static_cast<std::byte>(next & 0xff), data[words + at + 1] = static_cast<std::byte>(next >> 8);
    PartialPlane back;
    back.rect = p.rect;
    EXPECT_THAT(decodePixels(back, PixelPrecision::F16, 64, e.tileMask, e.tilesStored, e.rawBytes, PixelCompression::None, data),
                HasSubstr("non-finite")) << pixels << " pixels, infinity at " << at;
  }
  PartialPlane back;
  back.rect = p.rect;
  EXPECT_EQ(decodePixels(back, PixelPrecision::F16, 64, e.tileMask, e.tilesStored, e.rawBytes, PixelCompression::None, e.data), "");
  EXPECT_EQ(back.pixels, p.pixels);
}

TEST(PixelCodec, ANonFiniteHalfIsRefusedWhereverItSits) {
  // 45 pixels: two 16-pixel AVX2 blocks, an 8-pixel block and a 5-pixel
  // tail; then the same without AVX2 (8-pixel blocks and the tail).
  for (bool withoutAvx2 : {false, true}) {
    decodeWithoutAvx2(withoutAvx2);
    refuseANonFiniteHalfWhereverItSits(45);
    refuseANonFiniteHalfWhereverItSits(13);
  }
  decodeWithoutAvx2(false);
}

TEST(PixelCodec, StoredBytesAreTheFormatsPlanesDeltasAndBytes) {
  // DUMP_FORMAT.md, "Pixel data", written out independently: the stored
  // tiles' pixels in mask order, quantized, four planes, each delta-coded,
  // then byte-shuffled. 2-byte words take the encoder's vector path in
  // blocks of 8 pixels and the scalar loop for the rest.
  std::mt19937 rng(21);
  const PixelRect rect{3, 5, 60, 41};
  const PartialPlane p = randomPartial(rng, rect);
  for (PixelPrecision precision : {PixelPrecision::U16, PixelPrecision::F16}) {
    const EncodedPixels e = encodePixels(p, precision, {PixelCompression::None, 1, 16});
    std::vector<std::uint16_t> words;  // stored pixels' RGBA words, in storage order
    const int tilesX = (rect.width() + 15) / 16;
    for (std::uint32_t t = 0; t < e.tilesTotal; ++t) {
      if (!((e.tileMask[t / 8] >> (t % 8)) & 1u)) continue;
      const int x0 = rect.x0 + static_cast<int>(t) % tilesX * 16, y0 = rect.y0 + static_cast<int>(t) / tilesX * 16;
      for (int y = y0; y < std::min(y0 + 16, rect.y1); ++y)
        for (int x = x0; x < std::min(x0 + 16, rect.x1); ++x) {
          const PremultipliedRgba& px = p.at(x, y);
          for (float v : {px.r, px.g, px.b, px.a})
            words.push_back(precision == PixelPrecision::F16 ? halfFromFloat(v)
                                                            : static_cast<std::uint16_t>(v * 65535.0f + 0.5f));
        }
    }
    const std::size_t count = words.size() / 4;
    ASSERT_GT(count % 8, 0u) << count << " stored pixels: a scalar tail too";
    std::vector<std::byte> expected(words.size() * 2);
    for (std::size_t c = 0; c < 4; ++c) {
      std::uint16_t previous = 0;
      for (std::size_t i = 0; i < count; ++i) {
        const auto delta = static_cast<std::uint16_t>(words[4 * i + c] - previous);
        previous = words[4 * i + c];
        expected[c * count + i] = static_cast<std::byte>(delta & 0xff);
        expected[4 * count + c * count + i] = static_cast<std::byte>(delta >> 8);
      }
    }
    EXPECT_EQ(std::vector<std::byte>(e.data.begin(), e.data.end()), expected) << toString(precision);
  }
}

// A smooth partial, as a brick's: it compresses, so the codec asked for is used.
PartialPlane smoothPartial(PixelRect rect) {
  PartialPlane p;
  p.rect = rect;
  for (int y = rect.y0; y < rect.y1; ++y)
    for (int x = rect.x0; x < rect.x1; ++x) {
      const float a = static_cast<float>(x + 2 * y) / static_cast<float>(rect.x1 + 2 * rect.y1);
      p.pixels.push_back({a * 0.5f, a * 0.25f, a * 0.75f, a});
    }
  return p;
}

TEST(PixelCodec, EachCodecIsUsedAsAskedAndLz4IsTheDefault) {
  const PartialPlane p = smoothPartial({0, 0, 64, 48});
  EXPECT_EQ(encodePixels(p, PixelPrecision::F16, {}).compression, PixelCompression::Lz4);
  for (PixelCompression compression : {PixelCompression::Zstd, PixelCompression::Lz4}) {
    const EncodedPixels e = encodePixels(p, PixelPrecision::F16, {compression, 1, 16});
    EXPECT_EQ(e.compression, compression);
    EXPECT_LT(e.data.size(), e.rawBytes / 2);
  }
  // Noise that compression cannot shrink is stored raw, as the format allows.
  std::mt19937 rng(5);
  PartialPlane noise = smoothPartial({0, 0, 16, 16});
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  for (PremultipliedRgba& px : noise.pixels) px = {unit(rng), unit(rng), unit(rng), unit(rng)};
  const EncodedPixels e = encodePixels(noise, PixelPrecision::U8, {});  // uniform random bytes
  EXPECT_EQ(e.compression, PixelCompression::None);
  EXPECT_EQ(e.data.size(), e.rawBytes);
}

TEST(PixelCodec, ADamagedOrCutLz4BlockIsRefusedWithoutOverrun) {
  // The record's hash catches damage on disk first; this is the codec's own
  // guard, for a block damaged before it was hashed.
  const PartialPlane p = smoothPartial({0, 0, 40, 40});
  const EncodedPixels e = encodePixels(p, PixelPrecision::F16, {});
  ASSERT_EQ(e.compression, PixelCompression::Lz4);
  const auto decode = [&](std::span<const std::byte> data, std::uint64_t rawBytes) {
    PartialPlane back;
    back.rect = p.rect;
    return decodePixels(back, PixelPrecision::F16, 16, e.tileMask, e.tilesStored, rawBytes, PixelCompression::Lz4, data);
  };
  EXPECT_EQ(decode(e.data, e.rawBytes), "");
  EXPECT_THAT(decode(std::span(e.data).first(e.data.size() / 2), e.rawBytes), HasSubstr("LZ4 block"));
  std::vector<std::byte> wrongTokens(e.data.begin(), e.data.end());
  for (std::size_t i = 0; i < wrongTokens.size(); i += 3) wrongTokens[i] = std::byte{0xff};
  EXPECT_THAT(decode(wrongTokens, e.rawBytes), HasSubstr("LZ4 block"));
  // A tiny block claiming a huge raw length is refused before any buffer is sized.
  EXPECT_THAT(decode(std::span(e.data).first(8), e.rawBytes), HasSubstr("cannot hold"));
  // Raw planes handed over as LZ4 (the compression byte damaged) are refused too.
  const EncodedPixels raw = encodePixels(p, PixelPrecision::F16, {PixelCompression::None, 1, 16});
  EXPECT_THAT(decode(raw.data, raw.rawBytes), HasSubstr("LZ4 block"));
}

TEST(PixelCodec, DecodingIntoAUsedBufferLeavesNoStalePixels) {
  // A finish decodes partial after partial into one buffer: the tiles a
  // partial drops must read back transparent, whatever the buffer held.
  std::mt19937 rng(3);
  const PixelRect rect{0, 0, 70, 41};
  PartialPlane opaque;
  opaque.rect = rect;
  opaque.pixels.assign(static_cast<std::size_t>(rect.area()), {0.5f, 0.5f, 0.5f, 1.0f});
  const PartialPlane banded = randomPartial(rng, rect);  // every third tile column transparent
  PartialPlane buffer;
  const std::vector<const PartialPlane*> order{&opaque, &banded};
  for (const PartialPlane* p : order) {
    const EncodedPixels e = encodePixels(*p, PixelPrecision::F32, {});
    if (p == &banded) {
      ASSERT_LT(e.tilesStored, tileCount(rect, 16));
    }
    buffer.rect = rect;
    ASSERT_EQ(decodePixels(buffer, PixelPrecision::F32, 16, e.tileMask, e.tilesStored, e.rawBytes, e.compression, e.data), "");
  }
  EXPECT_EQ(buffer.pixels, banded.pixels);
}

// The tile-at-a-time decode a finish composites from hands over exactly the
// pixels the whole-partial decode writes, tile by tile in storage order,
// and only the stored tiles: every precision, edge tiles, with and without
// the AVX2 path; and it stops at a tile holding a non-finite value.
TEST(PixelCodec, VisitingTilesGivesThePixelsOfTheWholeDecode) {
  for (bool withoutAvx2 : {false, true}) {
    decodeWithoutAvx2(withoutAvx2);
    std::mt19937 rng(5);
    for (PixelRect rect : {PixelRect{3, 5, 70, 41}, PixelRect{7, 2, 8, 3}, PixelRect{1, 1, 50, 2}})
      for (PixelPrecision precision : {PixelPrecision::U8, PixelPrecision::U16, PixelPrecision::F16, PixelPrecision::F32}) {
        SCOPED_TRACE(fmt::format("{} {} without AVX2: {}", toString(rect), toString(precision), withoutAvx2));
        const PartialPlane p = randomPartial(rng, rect);
        const EncodedPixels e = encodePixels(p, precision, {PixelCompression::Lz4, 1, 16});
        PartialPlane whole;
        whole.rect = rect;
        ASSERT_EQ(decodePixels(whole, precision, 16, e.tileMask, e.tilesStored, e.rawBytes, e.compression, e.data), "");
        PartialPlane visited;
        visited.rect = rect;
        visited.pixels.assign(static_cast<std::size_t>(rect.area()), {-1, -1, -1, -1});  // unvisited pixels stay so
        std::uint32_t tiles = 0;
        int lastY = rect.y0, lastX = rect.x0 - 1;
        const PartialTileVisitor visit = [&](const PixelRect& tile, const PremultipliedRgba* pixels) {
          ++tiles;
          EXPECT_TRUE(tile.y0 > lastY || (tile.y0 == lastY && tile.x0 > lastX)) << "storage order";
          lastY = tile.y0, lastX = tile.x0;
          for (int y = tile.y0; y < tile.y1; ++y)
            for (int x = tile.x0; x < tile.x1; ++x)
              visited.at(x, y) = pixels[static_cast<std::size_t>((y - tile.y0) * tile.width() + (x - tile.x0))];
        };
        PartialPlane header;
        header.rect = rect;
        ASSERT_EQ(decodePixels(header, precision, 16, e.tileMask, e.tilesStored, e.rawBytes, e.compression, e.data,
                               &visit), "");
        EXPECT_TRUE(header.pixels.empty()) << "a visited decode writes no partial";
        EXPECT_EQ(tiles, e.tilesStored);
        for (std::size_t i = 0; i < whole.pixels.size(); ++i) {
          const PremultipliedRgba expected = whole.pixels[i].a == 0 && visited.pixels[i].a == -1 ? PremultipliedRgba{-1, -1, -1, -1}
                                                                                                  : whole.pixels[i];
          ASSERT_EQ(visited.pixels[i], expected) << "pixel " << i;
        }
      }
  }
  decodeWithoutAvx2(false);
  // A NaN in the second stored tile: the first is handed over, then the error.
  PartialPlane p;
  p.rect = {0, 0, 32, 16};
  p.pixels.assign(32 * 16, {0.25f, 0.25f, 0.25f, 0.5f});
  const EncodedPixels e = encodePixels(p, PixelPrecision::F16, {PixelCompression::None, 1, 16});
  std::vector<std::byte> data(e.data.begin(), e.data.end());
  const std::size_t words = 32 * 16 * 4, at = 256;  // pixel 256 opens tile 1; its red becomes +inf
  const auto delta = static_cast<std::uint16_t>(0x7c00 - halfFromFloat(0.25f));
  data[at] = static_cast<std::byte>(delta & 0xff), data[words + at] = static_cast<std::byte>(delta >> 8);
  int visits = 0;
  const PartialTileVisitor count = [&](const PixelRect&, const PremultipliedRgba*) { ++visits; };
  PartialPlane header;
  header.rect = p.rect;
  EXPECT_THAT(decodePixels(header, PixelPrecision::F16, 16, e.tileMask, e.tilesStored, e.rawBytes,
                           PixelCompression::None, data, &count), HasSubstr("non-finite"));
  EXPECT_EQ(visits, 1);
}

}  // namespace
}  // namespace kiln::formats::detail
