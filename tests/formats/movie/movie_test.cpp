// SPDX-License-Identifier: Apache-2.0
// Movies: what is encoded decodes back through libavformat/libavcodec with
// the same frame count, size and order (a frame number is written into each
// frame as 8 black/white blocks) and the same mean colour within a stated
// tolerance; three concatenated segments equal one movie of the same frames;
// bad input gets clear errors and leaves nothing under the final name.
#include "kiln_test.h"

#include <fstream>

#include <fmt/format.h>

#include "kiln/core/error.h"
#include "kiln/formats/movie.h"

namespace kiln::formats {
namespace {

using kiln::testing::TempFolder;
using ::testing::AllOf;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

constexpr int kW = 256, kH = 128;

// A smooth colour field that changes with n, and n in binary in the top row.
RgbaImage numberedFrame(int n, int w = kW, int h = kH) {
  RgbaImage img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float fx = static_cast<float>(x) / w, fy = static_cast<float>(y) / h;
      img.at(x, y) = {0.2f + 0.5f * fx, 0.3f + 0.02f * static_cast<float>(n % 10), 0.6f * fy, 1.0f};
    }
  for (int bit = 0; bit < 8; ++bit) {
    const float v = (n >> bit) & 1 ? 1.0f : 0.0f;
    for (int y = 0; y < 16; ++y)
      for (int x = bit * 32; x < bit * 32 + 32; ++x) img.at(x, y) = {v, v, v, 1.0f};
  }
  return img;
}

int readNumber(const RgbaImage& img) {
  int n = 0;
  const int bw = img.width / 8, bh = img.height / 8;
  for (int bit = 0; bit < 8; ++bit) {
    const PremultipliedRgba p = img.at(bit * bw + bw / 2, bh / 2);
    if (p.g > 0.5f) n |= 1 << bit;
  }
  return n;
}

PremultipliedRgba meanBelowTheBits(const RgbaImage& img) {
  double r = 0, g = 0, b = 0;
  long long count = 0;
  for (int y = img.height / 4; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x, ++count) {
      r += img.at(x, y).r, g += img.at(x, y).g, b += img.at(x, y).b;
    }
  return {static_cast<float>(r / count), static_cast<float>(g / count), static_cast<float>(b / count), 1};
}

struct Case {
  std::string file;
  MovieOptions options;
  float meanTolerance;
};

TEST(Movie, EncodedFramesDecodeInOrderWithTheirColours) {
  TempFolder tmp;
  std::vector<Case> cases;
  MovieOptions fast;
  fast.preset = "ultrafast";
  cases.push_back({"vp9.webm", fast, 4.0f / 255});
  cases.push_back({"h264.mp4", fast, 4.0f / 255});
  MovieOptions full = fast;
  full.chroma = ChromaFormat::Yuv444;
  cases.push_back({"h264-444.mp4", full, 4.0f / 255});
  MovieOptions lossless;
  lossless.lossless = true;
  cases.push_back({"ffv1.mkv", lossless, 0.5f / 255});
  for (const Case& c : cases) {
    const fs::path path = tmp.path() / c.file;
    MovieEncoder encoder(path, c.options);
    for (int n = 0; n < 20; ++n) encoder.addFrame(numberedFrame(n));
    encoder.finish();
    const DecodedMovie movie = decodeMovie(path);
    ASSERT_EQ(movie.frames.size(), 20u) << c.file;
    EXPECT_EQ(movie.width, kW) << c.file;
    EXPECT_EQ(movie.height, kH) << c.file;
    EXPECT_NEAR(movie.framesPerSecond, 30.0, 1e-6) << c.file;
    for (int n = 0; n < 20; ++n) {
      EXPECT_EQ(readNumber(movie.frames[static_cast<std::size_t>(n)]), n) << c.file;
      const PremultipliedRgba got = meanBelowTheBits(movie.frames[static_cast<std::size_t>(n)]);
      const PremultipliedRgba want = meanBelowTheBits(numberedFrame(n));
      EXPECT_NEAR(got.r, want.r, c.meanTolerance) << c.file << " frame " << n;
      EXPECT_NEAR(got.g, want.g, c.meanTolerance) << c.file << " frame " << n;
      EXPECT_NEAR(got.b, want.b, c.meanTolerance) << c.file << " frame " << n;
    }
  }
  // Lossless is bit-exact at 8 bits.
  const DecodedMovie exact = decodeMovie(tmp.path() / "ffv1.mkv");
  EXPECT_LE(kiln::testing::maxDifference(exact.frames[7], numberedFrame(7)), 0.5f / 255 + 1e-6f);
}

TEST(Movie, FramesAreCompositedOverTheBackground) {
  TempFolder tmp;
  MovieOptions o;
  o.lossless = true;
  o.background = {0.0f, 0.0f, 1.0f, 1.0f};
  RgbaImage half(16, 16);
  for (auto& p : half.pixels) p = {0.5f, 0.0f, 0.0f, 0.5f};  // premultiplied red at 50 %
  MovieEncoder e(tmp.path() / "bg.mkv", o);
  e.addFrame(half);
  e.finish();
  const PremultipliedRgba p = decodeMovie(tmp.path() / "bg.mkv").frames[0].at(3, 3);
  EXPECT_NEAR(p.r, 0.5f, 1.0f / 255);
  EXPECT_NEAR(p.b, 0.5f, 1.0f / 255);
}

TEST(Movie, FitKeepsAspectAndEvenSides) {
  TempFolder tmp;
  MovieOptions o;
  o.preset = "ultrafast";
  o.fitWidth = 101;
  o.fitHeight = 101;
  MovieEncoder e(tmp.path() / "fit.mp4", o);
  e.addFrame(numberedFrame(3, 300, 200));
  e.finish();
  EXPECT_EQ(e.width(), 100);
  EXPECT_EQ(e.height(), 66);
  EXPECT_EQ(decodeMovie(tmp.path() / "fit.mp4").width, 100);
}

TEST(Movie, ThreeSegmentsConcatenateIntoOneMovie) {
  TempFolder tmp;
  for (const std::string ext : {"mp4", "webm"}) {
    MovieOptions o;
    o.preset = "ultrafast";
    std::vector<fs::path> segments;
    for (int s = 0; s < 3; ++s) {
      segments.push_back(tmp.path() / fmt::format("seg{}.{}", s, ext));
      MovieEncoder e(segments.back(), o);
      for (int n = 10 * s; n < 10 * s + 10; ++n) e.addFrame(numberedFrame(n));
      e.finish();
    }
    MovieEncoder whole(tmp.path() / ("whole." + ext), o);
    for (int n = 0; n < 30; ++n) whole.addFrame(numberedFrame(n));
    whole.finish();
    concatMovies(segments, tmp.path() / ("joined." + ext));

    const DecodedMovie joined = decodeMovie(tmp.path() / ("joined." + ext));
    const DecodedMovie one = decodeMovie(tmp.path() / ("whole." + ext));
    ASSERT_EQ(joined.frames.size(), 30u) << ext;
    ASSERT_EQ(one.frames.size(), 30u) << ext;
    EXPECT_NEAR(joined.durationSeconds, one.durationSeconds, 1.0 / 30 + 1e-3) << ext;
    for (int n = 0; n < 30; ++n) {
      EXPECT_EQ(readNumber(joined.frames[static_cast<std::size_t>(n)]), n) << ext << ": no gap or duplicate at a seam";
      const PremultipliedRgba a = meanBelowTheBits(joined.frames[static_cast<std::size_t>(n)]);
      const PremultipliedRgba b = meanBelowTheBits(one.frames[static_cast<std::size_t>(n)]);
      EXPECT_NEAR(a.g, b.g, 2.0f / 255) << ext << " frame " << n;
    }
  }
}

TEST(Movie, BadInputGivesClearErrorsAndNoPartialMovie) {
  TempFolder tmp;
  KILN_EXPECT_THROW_WITH(MovieEncoder(tmp.path() / "x.avi", {}), InvalidArgument, HasSubstr("x.avi"),
                         HasSubstr("expected .webm, .mp4 or .mkv"));
  {
    MovieOptions o;
    o.codec = "nonesuch";
    MovieEncoder e(tmp.path() / "y.mp4", o);
    KILN_EXPECT_THROW_WITH(e.addFrame(numberedFrame(0)), InvalidArgument, HasSubstr("'nonesuch' is not in this libavcodec"));
  }
  {
    MovieOptions o;
    o.codec = "ffv1";
    MovieEncoder e(tmp.path() / "z.webm", o);
    KILN_EXPECT_THROW_WITH(e.addFrame(numberedFrame(0)), InvalidArgument, HasSubstr("cannot hold ffv1"));
  }
  {
    MovieOptions o;
    o.preset = "ultrafast";
    MovieEncoder e(tmp.path() / "sizes.mp4", o);
    e.addFrame(numberedFrame(0));
    KILN_EXPECT_THROW_WITH(e.addFrame(numberedFrame(1, 128, 128)), InvalidArgument, HasSubstr("frame 1 is 128x128"),
                           HasSubstr("256x128"));
  }  // abandoned: nothing under the final name, no temporary file
  EXPECT_FALSE(fs::exists(tmp.path() / "sizes.mp4"));
  {
    MovieEncoder e(tmp.path() / "empty.webm", {});
    KILN_EXPECT_THROW_WITH(e.finish(), InvalidArgument, HasSubstr("no frames"));
  }
  EXPECT_FALSE(fs::exists(tmp.path() / "empty.webm"));
  { std::ofstream(tmp.path() / "blocker") << "x"; }
  MovieEncoder blocked(tmp.path() / "blocker" / "m.mp4", {});
  KILN_EXPECT_THROW_WITH(blocked.addFrame(numberedFrame(0)), IoError, HasSubstr("blocker"));
  for (const auto& e : fs::directory_iterator(tmp.path()))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  KILN_EXPECT_THROW_WITH(concatMovies({}, tmp.path() / "j.mp4"), InvalidArgument, HasSubstr("no segments"));
  // Options no encoder can honour are refused when the movie is opened (a
  // preset, a crf or a background out of range used to be passed on or
  // ignored in silence).
  const auto refused = [&](auto change, const char* message) {
    MovieOptions o;
    change(o);
    KILN_EXPECT_THROW_WITH(MovieEncoder(tmp.path() / "o.webm", o), InvalidArgument,
                           AllOf(HasSubstr("o.webm"), HasSubstr(message)));
  };
  refused([](MovieOptions& o) { o.framesPerSecond = 0; }, "0 frames per second; expected 1..1000");
  refused([](MovieOptions& o) { o.crf = -5; }, "crf -5; expected 0..63");
  refused([](MovieOptions& o) { o.crf = 64; }, "crf 64; expected 0..63");
  refused([](MovieOptions& o) { o.preset = "warp"; }, "preset 'warp'; expected ultrafast");
  refused([](MovieOptions& o) { o.fitWidth = 640; }, "fit 640x0; expected W, H >= 2");
  refused([](MovieOptions& o) { o.fitWidth = o.fitHeight = 1; }, "fit 1x1");
  refused([](MovieOptions& o) { o.background = {2, 0, 0, 1}; }, "background (2, 0, 0); expected R, G, B in 0..1");
  refused([](MovieOptions& o) { o.threads = -3; }, "-3 encoder threads");
  MovieOptions edge;
  edge.crf = 0, edge.preset = "veryslow", edge.fitWidth = edge.fitHeight = 2;
  EXPECT_NO_THROW(MovieEncoder(tmp.path() / "o.webm", edge));
}

}  // namespace
}  // namespace kiln::formats
