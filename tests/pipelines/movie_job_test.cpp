// SPDX-License-Identifier: Apache-2.0
// Movies of finished spans: from an image folder (one view, tiled views,
// missing frames under each policy) and straight from a finish run.
#include "kiln_test.h"

#include <fmt/format.h>

#include "kiln/core/error.h"
#include "kiln/finish/finish_span.h"
#include "kiln/formats/image_io.h"
#include "kiln/scenes/star_run.h"
#include "kiln/pipelines/movie_job.h"

namespace kiln::pipelines {
namespace {

using kiln::testing::TempFolder;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

RgbaImage flat(PremultipliedRgba c, int w = 64, int h = 32) {
  RgbaImage img(w, h);
  for (auto& p : img.pixels) p = c;
  return img;
}

// view "a" is red, view "b" is blue; dumps 0..5, with a.000003 missing.
fs::path folderWithAGap(const TempFolder& tmp) {
  const fs::path dir = tmp.path() / "images";
  for (int d = 0; d < 6; ++d) {
    if (d != 3) formats::writeImage(dir / fmt::format("a.{:06}.png", d), flat({0.8f, 0.1f, 0.1f, 1}));
    formats::writeImage(dir / fmt::format("b.{:06}.png", d), flat({0.1f, 0.1f, 0.8f, 1}));
  }
  return dir;
}

MovieFolderOptions optionsFor(const fs::path& dir, const fs::path& out, std::vector<std::string> views) {
  MovieFolderOptions o;
  o.imageFolder = dir;
  o.output = out;
  o.views = std::move(views);
  o.movie.lossless = true;
  return o;
}

TEST(MovieJob, MissingFramesFollowThePolicy) {
  TempFolder tmp;
  const fs::path dir = folderWithAGap(tmp);
  MovieFolderOptions o = optionsFor(dir, tmp.path() / "a.mkv", {"a"});
  KILN_EXPECT_THROW_WITH(makeMovieFromFolder(o), Error, HasSubstr("1 of 6 frames (every 1 dumps from 000000 to 000005) are missing (view a: dump 000003)"),
                         HasSubstr("nothing was written"));
  EXPECT_FALSE(fs::exists(o.output));

  o.missing = MissingFrames::Hold;
  MovieSummary held = makeMovieFromFolder(o);
  EXPECT_EQ(held.frames, 6);
  EXPECT_EQ(held.held, 1);
  EXPECT_EQ(formats::decodeMovie(o.output).frames.size(), 6u);

  o.missing = MissingFrames::Skip;
  o.output = tmp.path() / "skip.mkv";
  MovieSummary skipped = makeMovieFromFolder(o);
  EXPECT_EQ(skipped.frames, 5);
  EXPECT_EQ(skipped.skipped, std::vector<std::uint64_t>{3});
  EXPECT_EQ(formats::decodeMovie(o.output).frames.size(), 5u);
}

TEST(MovieJob, TwoViewsSideBySide) {
  TempFolder tmp;
  MovieFolderOptions o = optionsFor(folderWithAGap(tmp), tmp.path() / "pair.mkv", {"b", "a"});
  o.missing = MissingFrames::Skip;
  o.poster = tmp.path() / "poster.png";
  makeMovieFromFolder(o);
  const formats::DecodedMovie movie = formats::decodeMovie(o.output);
  ASSERT_EQ(movie.width, 128);
  ASSERT_EQ(movie.height, 32);
  EXPECT_NEAR(movie.frames[0].at(10, 10).b, 0.8f, 1.0f / 255);   // left: b
  EXPECT_NEAR(movie.frames[0].at(100, 10).r, 0.8f, 1.0f / 255);  // right: a
  EXPECT_EQ(formats::readImage(o.poster).width, 128);
}

// A dump every 20 steps (dump number = step), 0..200, with 120 missing.
fs::path folderAtSolverCadence(const TempFolder& tmp) {
  const fs::path dir = tmp.path() / "cadence";
  for (int d = 0; d <= 200; d += 20)
    if (d != 120) formats::writeImage(dir / fmt::format("a.{:06}.png", d), flat({0.8f, 0.1f, 0.1f, 1}, 16, 8));
  return dir;
}

TEST(MovieJob, FramesFollowTheDumpsCadence) {
  TempFolder tmp;
  MovieFolderOptions o = optionsFor(folderAtSolverCadence(tmp), tmp.path() / "a.mkv", {"a"});
  // One gap in a cadence of 20, not 191 missing dump numbers.
  KILN_EXPECT_THROW_WITH(makeMovieFromFolder(o), Error, HasSubstr("1 of 11 frames (every 20 dumps"),
                         HasSubstr("view a: dump 000120)"));
  o.missing = MissingFrames::Skip;
  MovieSummary s = makeMovieFromFolder(o);
  EXPECT_EQ(s.cadence, 20u);
  EXPECT_EQ(s.frames, 10);
  EXPECT_EQ(s.skipped, std::vector<std::uint64_t>{120});
  ASSERT_EQ(s.missing.size(), 1u);  // reported once
  // A coarser stride through the span, as --span 40:200:40 or --every 40.
  o.firstDump = 40, o.lastDump = 200, o.every = 40;
  o.output = tmp.path() / "stride.mkv";
  s = makeMovieFromFolder(o);
  EXPECT_EQ(s.frames, 4);  // 40, 80, 160, 200 (120 left out)
  EXPECT_EQ(s.skipped, std::vector<std::uint64_t>{120});
  EXPECT_EQ(formats::decodeMovie(o.output).frames.size(), 4u);
}

TEST(MovieJob, ViewsOfDifferentSizesAreFittedIntoTheirTiles) {
  TempFolder tmp;
  const fs::path dir = tmp.path() / "sizes";
  formats::writeImage(dir / "wide.000000.png", flat({0.8f, 0.1f, 0.1f, 1}, 64, 32));
  formats::writeImage(dir / "small.000000.png", flat({0.1f, 0.1f, 0.8f, 1}, 16, 16));
  MovieFolderOptions o = optionsFor(dir, tmp.path() / "tiles.mkv", {"wide", "small"});
  makeMovieFromFolder(o);
  const formats::DecodedMovie movie = formats::decodeMovie(o.output);
  ASSERT_EQ(movie.width, 128);  // two cells of the largest view's 64 x 32
  ASSERT_EQ(movie.height, 32);
  const RgbaImage& f = movie.frames[0];
  EXPECT_NEAR(f.at(10, 10).r, 0.8f, 1.0f / 255);
  // The 16 x 16 view scaled to 32 x 32, centred in its 64 x 32 cell: x 80..111.
  EXPECT_NEAR(f.at(96, 16).b, 0.8f, 1.0f / 255);
  EXPECT_NEAR(f.at(70, 16).b, 0.0f, 1.0f / 255);  // beside it: the background
  EXPECT_NEAR(f.at(120, 16).b, 0.0f, 1.0f / 255);
}

TEST(MovieJob, DescribesMissingFramesOncePerView) {
  EXPECT_EQ(describeMissing({{"a", 3}, {"b", 3}, {"a", 4}}), "view a: dumps 000003, 000004; view b: dump 000003");
  std::vector<MissingFrame> many;
  for (std::uint64_t d = 0; d < 12; ++d) many.push_back({"a", d});
  EXPECT_THAT(describeMissing(many, 3), HasSubstr("000002 and 9 more"));
  EXPECT_EQ(dumpCadence({0, 20, 40, 100}), 20u);
  EXPECT_EQ(dumpCadence({5}), 1u);
}

TEST(MovieJob, FolderErrorsNameTheViews) {
  TempFolder tmp;
  const fs::path dir = folderWithAGap(tmp);
  KILN_EXPECT_THROW_WITH(makeMovieFromFolder(optionsFor(dir, tmp.path() / "m.mkv", {})), InvalidArgument,
                         HasSubstr("2 views (a, b)"));
  KILN_EXPECT_THROW_WITH(makeMovieFromFolder(optionsFor(dir, tmp.path() / "m.mkv", {"c"})), InvalidArgument,
                         HasSubstr("no images of view 'c'"));
  KILN_EXPECT_THROW_WITH(makeMovieFromFolder(optionsFor(dir, tmp.path() / "m.gif", {"a"})), InvalidArgument,
                         HasSubstr("expected .webm, .mp4 or .mkv"));
  const fs::path empty = tmp.path() / "empty";
  fs::create_directories(empty);
  KILN_EXPECT_THROW_WITH(makeMovieFromFolder(optionsFor(empty, tmp.path() / "m.mkv", {})), InvalidArgument,
                         HasSubstr("no finished images in it (expected .png, .ppm or .exr files named {view}.{dump}"));
}

TEST(MovieJob, StraightFromAFinishRunWithoutImageFiles) {
  TempFolder tmp;
  const std::vector<View> views = scenes::starViews(16, 48, 32);
  for (std::uint64_t d = 0; d < 4; ++d) scenes::renderStarStep(tmp.path() / "dumps", d, 16, {{{0, 8, 16}, {0, 16}, {0, 16}}}, views, 1);
  formats::MovieOptions mo;
  mo.lossless = true;
  MovieAssembler movie(tmp.path() / "star.mkv", {"star"}, 0, MissingFrames::Error, mo);
  std::vector<RgbaImage> expected;
  finish::FinishOptions f;
  f.dumpRoot = tmp.path() / "dumps";
  f.onStep = [&](std::uint64_t dump, const std::vector<finish::FinishedImage>& images) {
    std::map<std::string, const RgbaImage*> byName;
    for (const auto& i : images) byName[i.view->name] = i.image;
    expected.push_back(*byName.at("star"));
    movie.addStep(dump, byName);
  };
  ASSERT_TRUE(finish::finishSpan(f).ok());
  EXPECT_EQ(movie.finish().frames, 4);
  EXPECT_FALSE(fs::exists(tmp.path() / "star.000000.png"));
  const formats::DecodedMovie decoded = formats::decodeMovie(tmp.path() / "star.mkv");
  ASSERT_EQ(decoded.frames.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i)
    EXPECT_LE(kiln::testing::maxDifference(decoded.frames[i], expected[i]), 0.5f / 255 + 1e-6f) << "frame " << i;
}

}  // namespace
}  // namespace kiln::pipelines
