// SPDX-License-Identifier: Apache-2.0
// kiln's own PNG (lodepng + libdeflate whole, libspng in bands) and PPM codecs, checked against a second decoder
// (OpenImageIO, through the module) and by round trips: 8- and 16-bit PNG,
// RGB when opaque, straight alpha, every compression level, banded writes,
// errors that name the file; EXR through the module.
#include "kiln_test.h"

#include <cmath>
#include <fstream>
#include <limits>
#include <random>

#include <fmt/format.h>

#include "kiln/core/error.h"
#include "kiln/formats/image_io.h"
#include "codecs.h"

namespace kiln::formats {
namespace {

using kiln::testing::maxDifference;
using kiln::testing::TempFolder;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

// A gradient with every alpha from 0 to 1 and colour below it (premultiplied).
RgbaImage gradient(int w, int h, bool opaque) {
  RgbaImage img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float a = opaque ? 1.0f : static_cast<float>(x) / static_cast<float>(w - 1);
      const float r = static_cast<float>(y) / static_cast<float>(h - 1);
      img.at(x, y) = {r * a, (1 - r) * a, 0.5f * a, a};
    }
  return img;
}

TEST(ImageIo, PngDecodesTheSameWithOpenImageIO) {
  TempFolder tmp;
  for (int bits : {8, 16})
    for (bool opaque : {true, false}) {
      const RgbaImage image = gradient(37, 23, opaque);
      const fs::path path = tmp.path() / fmt::format("g{}{}.png", bits, opaque ? "rgb" : "rgba");
      ImageWriteOptions o;
      o.pngBits = bits;
      writeImage(path, image, o);
      const RgbaImage ours = readImage(path), theirs = readImageWithOpenImageIO(path);
      const float step = bits == 8 ? 1.0f / 255 : 1.0f / 65535;
      EXPECT_LE(maxDifference(ours, theirs), 1e-6f) << path;
      EXPECT_LE(maxDifference(ours, image), step) << path;  // one rounding of straight colour, then x alpha
    }
}

TEST(ImageIo, EveryPngCompressionLevelHoldsTheSamePixels) {
  TempFolder tmp;
  const RgbaImage image = gradient(64, 48, false);
  std::vector<std::uintmax_t> sizes;
  for (int level = 0; level <= 9; level += 3) {
    ImageWriteOptions o;
    o.pngCompression = level;
    const fs::path path = tmp.path() / fmt::format("c{}.png", level);
    writeImage(path, image, o);
    EXPECT_LE(maxDifference(readImageWithOpenImageIO(path), image), 1.0f / 255);
    sizes.push_back(fs::file_size(path));
  }
  EXPECT_GT(sizes.front(), sizes.back());  // 0 stores, 9 compresses
  ImageWriteOptions bad;
  bad.pngCompression = 10;
  KILN_EXPECT_THROW_WITH(writeImage(tmp.path() / "x.png", image, bad), InvalidArgument, HasSubstr("x.png"),
                         HasSubstr("compression 10"));
}

TEST(ImageIo, PpmIsTheImageOverBlackAndReadsBack) {
  TempFolder tmp;
  const RgbaImage image = gradient(19, 11, false);
  writeImage(tmp.path() / "g.ppm", image);
  const RgbaImage ours = readImage(tmp.path() / "g.ppm"), theirs = readImageWithOpenImageIO(tmp.path() / "g.ppm");
  EXPECT_LE(maxDifference(ours, theirs), 1e-6f);
  for (std::size_t i = 0; i < image.pixels.size(); ++i) {
    EXPECT_NEAR(ours.pixels[i].r, image.pixels[i].r, 0.5f / 255 + 1e-6f);
    EXPECT_EQ(ours.pixels[i].a, 1.0f);
  }
  std::ofstream(tmp.path() / "bad.ppm") << "P6\n4 4\n255\nshort";
  KILN_EXPECT_THROW_WITH(readImage(tmp.path() / "bad.ppm"), FormatError, HasSubstr("bad.ppm"), HasSubstr("truncated"));
}

TEST(ImageIo, BandsOfRowsMakeTheWholeImage) {
  TempFolder tmp;
  const RgbaImage image = gradient(32, 30, false);
  for (const char* ext : {"png", "ppm", "exr"}) {
    const fs::path path = tmp.path() / fmt::format("bands.{}", ext);
    ImageRowWriter writer(path, 32, 30, true);
    for (int y = 0; y < 30; y += 7) {
      RgbaImage rows(32, std::min(7, 30 - y));
      for (int r = 0; r < rows.height; ++r)
        for (int x = 0; x < 32; ++x) rows.at(x, r) = image.at(x, y + r);
      writer.write(rows);
    }
    EXPECT_FALSE(fs::exists(path)) << "not published before commit";
    writer.commit();
    const RgbaImage back = readImage(path);
    if (std::string(ext) == "exr") {
      EXPECT_EQ(maxDifference(back, image), 0.0f);  // float, premultiplied
    } else if (std::string(ext) == "png") {
      EXPECT_LE(maxDifference(back, image), 1.0f / 255);
    } else {  // PPM has no alpha: the premultiplied colour over black, opaque
      ASSERT_EQ(back.width, 32);
      ASSERT_EQ(back.height, 30);
      for (int y = 0; y < 30; ++y)
        for (int x = 0; x < 32; ++x) {
          const PremultipliedRgba a = back.at(x, y), b = image.at(x, y);
          ASSERT_NEAR(a.r, b.r, 0.5f / 255 + 1e-6f) << x << "," << y;
          ASSERT_NEAR(a.g, b.g, 0.5f / 255 + 1e-6f) << x << "," << y;
          ASSERT_NEAR(a.b, b.b, 0.5f / 255 + 1e-6f) << x << "," << y;
          ASSERT_EQ(a.a, 1.0f);
        }
    }
  }
}

// A whole image is encoded at once (lodepng + libdeflate), rows in bands
// are streamed (libspng): both must store the same pixels, at every depth,
// with and without alpha, at the fast and the default levels.
TEST(ImageIo, AWholePngAndTheSameRowsInBandsHoldTheSamePixels) {
  TempFolder tmp;
  for (int bits : {8, 16})
    for (bool opaque : {true, false})
      for (int level : {1, 6}) {
        const RgbaImage image = gradient(41, 29, opaque);
        ImageWriteOptions o;
        o.pngBits = bits;
        o.pngCompression = level;
        const std::string name = fmt::format("{}bit-{}-level{}", bits, opaque ? "rgb" : "rgba", level);
        const fs::path whole = tmp.path() / (name + "-whole.png"), banded = tmp.path() / (name + "-bands.png");
        writeImage(whole, image, o);
        ImageRowWriter writer(banded, 41, 29, !opaque, o);
        for (int y = 0; y < 29; y += 8) {
          RgbaImage rows(41, std::min(8, 29 - y));
          for (int r = 0; r < rows.height; ++r)
            for (int x = 0; x < 41; ++x) rows.at(x, r) = image.at(x, y + r);
          writer.write(rows);
        }
        writer.commit();
        const RgbaImage a = readImage(whole), b = readImage(banded);
        EXPECT_EQ(maxDifference(a, b), 0.0f) << name;
        EXPECT_LE(maxDifference(a, readImageWithOpenImageIO(whole)), 1e-6f) << name;  // its own division
        EXPECT_LE(maxDifference(a, image), bits == 8 ? 1.0f / 255 : 1.0f / 65535) << name;
      }
}

TEST(ImageIo, VectorRowPackingGivesTheScalarBytes) {
  // Every special value in every channel, and random pixels, in rows whose
  // lengths leave every tail (the vector path takes 4 pixels at a time).
  const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
  const float specials[] = {0.0f, -0.0f, 1.0f, 0.5f, 1.5f, -0.25f, inf, -inf, nan, 1e-30f, 0.99999f, 0.001961f, 0.498f};
  std::vector<PremultipliedRgba> pixels;
  for (float a : specials)
    for (float c : specials) pixels.push_back({c, 0.25f * a, c * a, a});
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> unit(-0.1f, 1.1f);
  for (int i = 0; i < 203; ++i) pixels.push_back({unit(rng), unit(rng), unit(rng), unit(rng)});
  for (bool alpha : {false, true})
    for (std::size_t n : {pixels.size(), std::size_t{1}, std::size_t{2}, std::size_t{3}, std::size_t{5}, std::size_t{7}}) {
      std::vector<std::uint8_t> fast(n * 4 + 16, 0xab), slow(n * 4 + 16, 0xab);
      detail::packRow8(pixels.data(), n, alpha, fast.data());
      detail::packRow8Scalar(pixels.data(), n, alpha, slow.data());
      EXPECT_EQ(fast, slow) << (alpha ? "RGBA" : "RGB") << ", " << n << " pixels";  // nothing written past the row either
    }
  // And the rounding itself: to nearest, clamped; alpha 0 gives black; the
  // colour is divided by alpha (0.1 of 0.2 is half).
  const PremultipliedRgba edge[] = {{0.6f / 255, 0.4f / 255, 2.0f, 1.0f}, {0.25f, 0.25f, 0.25f, 0.0f},
                                    {0.1f, 0.0f, 0.2f, 0.2f}, {0, 0, 0, 1}};
  std::uint8_t rgba[16];
  detail::packRow8(edge, 4, true, rgba);
  EXPECT_EQ(std::vector<int>(rgba, rgba + 16),
            (std::vector<int>{1, 0, 255, 255, 0, 0, 0, 0, 128, 0, 255, 51, 0, 0, 0, 255}));
}

TEST(ImageIo, ErrorsNameTheFile) {
  TempFolder tmp;
  KILN_EXPECT_THROW_WITH(readImage(tmp.path() / "none.png"), IoError, HasSubstr("none.png"));
  std::ofstream(tmp.path() / "junk.png") << "not a png";
  KILN_EXPECT_THROW_WITH(readImage(tmp.path() / "junk.png"), IoError, HasSubstr("junk.png"));
  KILN_EXPECT_THROW_WITH(writeImage(tmp.path() / "junk.png" / "x.png", gradient(4, 4, true)), Error,
                         HasSubstr("junk.png"), HasSubstr("cannot create folder"));
  EXPECT_THAT(imageLibraryVersion(), HasSubstr("libspng"));
  EXPECT_THAT(imageLibraryVersion(), HasSubstr("OpenImageIO"));
}

}  // namespace
}  // namespace kiln::formats
