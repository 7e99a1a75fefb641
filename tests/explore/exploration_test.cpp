// SPDX-License-Identifier: Apache-2.0
// Exploration files and range compositing: every range I..J from the sparse
// table equals the direct composite of its shells; file round trips at every
// precision; appending keeps earlier dumps intact (and an interrupted append
// changes nothing); a truncated file is named in a clear error.
#include "kiln_test.h"

#include <fstream>
#include <random>

#include <fmt/format.h>

#include "kiln/core/error.h"
#include "kiln/explore/exploration.h"
#include "kiln/finish/composite.h"
#include "kiln/formats/dump.h"
#include "kiln/formats/exploration_file.h"
#include "kiln/formats/image_io.h"
#if KILN_HAVE_FFMPEG
#include "kiln/formats/movie.h"
#endif
#include "kiln/scenes/star_run.h"

namespace kiln::explore {
namespace {

using kiln::testing::maxDifference;
using kiln::testing::TempFolder;
using ::testing::HasSubstr;
using ::testing::StartsWith;
namespace fs = std::filesystem;

std::vector<RgbaImage> randomLayers(std::mt19937& rng, int n, int w, int h) {
  std::uniform_real_distribution<float> unit(0, 1);
  std::vector<RgbaImage> layers;
  for (int l = 0; l < n; ++l) {
    RgbaImage image(w, h);
    for (PremultipliedRgba& p : image.pixels) {
      const float a = unit(rng) < 0.2f ? 0.0f : unit(rng) * 0.6f;
      p = {a * unit(rng), a * unit(rng), a * unit(rng), a};
    }
    layers.push_back(std::move(image));
  }
  return layers;
}

TEST(RangeCompositor, EveryRangeEqualsTheDirectCompositeOfItsLayers) {
  std::mt19937 rng(9);
  for (int n : {1, 2, 5, 8, 13, 16}) {
    const std::vector<RgbaImage> layers = randomLayers(rng, n, 17, 9);
    const RangeCompositor table(layers);
    int ranges = 0;
    for (int i = 0; i < n; ++i)
      for (int j = i; j < n; ++j) {
        RgbaImage direct(17, 9);
        for (int k = i; k <= j; ++k) finish::accumulateBehind(direct.pixels.data(), layers[k].pixels.data(), direct.pixels.size());
        // Two stored entries of 16 bits each, one "over": within 2/65535.
        ASSERT_LE(maxDifference(table.composite(i, j), direct), 2.0f / 65535) << n << " layers, range " << i << ".." << j;
        ++ranges;
      }
    EXPECT_EQ(ranges, n * (n + 1) / 2);
  }
  EXPECT_EQ(allRanges(16).size(), 136u);
  EXPECT_EQ(allRanges(32).size(), 528u);
  const RangeCompositor table(randomLayers(rng, 4, 2, 2));
  KILN_EXPECT_THROW_WITH(table.composite(3, 1), InvalidArgument, HasSubstr("layer range 3..1"));
}

formats::ExplorationInfo shellInfo(PixelPrecision precision, int layers = 3) {
  formats::ExplorationInfo info;
  info.view.name = "fv";
  info.view.camera.projection = Projection::LonLat;
  info.view.camera.eye = {0, 0, 0};
  info.view.camera.lookAt = {1, 0, 0};
  info.view.width = 24;
  info.view.height = 6;
  for (int i = 0; i <= layers; ++i) info.view.shellRadii.push_back(0.2 + 0.1 * i);
  info.variable = "FV";
  info.precision = precision;
  return info;
}

TEST(ExplorationFile, RoundTripsAtEveryPrecision) {
  TempFolder tmp;
  std::mt19937 rng(4);
  for (auto [precision, tolerance] : {std::pair{PixelPrecision::F32, 0.0f}, std::pair{PixelPrecision::F16, 1.0f / 2048},
                                      std::pair{PixelPrecision::U16, 0.5f / 65535}, std::pair{PixelPrecision::U8, 0.5f / 255}}) {
    const fs::path path = tmp.path() / fmt::format("{}.h5", toString(precision));
    const formats::ExplorationInfo info = shellInfo(precision);
    std::vector<formats::ExplorationStep> steps{{10, randomLayers(rng, 3, 24, 6)}, {20, randomLayers(rng, 3, 24, 6)}};
    formats::writeExploration(path, info, steps, false);
    const formats::ExplorationReader r(path);
    EXPECT_EQ(r.info().dumps, (std::vector<std::uint64_t>{10, 20}));
    EXPECT_EQ(r.info().variable, "FV");
    EXPECT_EQ(r.info().view, info.view);
    EXPECT_EQ(r.info().precision, precision);
    for (std::size_t d = 0; d < 2; ++d)
      for (int l = 0; l < 3; ++l)
        EXPECT_LE(maxDifference(r.readLayer(d, l), steps[d].layers[static_cast<std::size_t>(l)]), tolerance * 1.0001f)
            << toString(precision) << " dump " << d << " layer " << l;
    KILN_EXPECT_THROW_WITH(r.dumpIndex(15), InvalidArgument, HasSubstr("no dump 15; it holds 10, 20"));
  }
}

TEST(ExplorationFile, AppendingKeepsEarlierDumpsAndAnInterruptedAppendChangesNothing) {
  TempFolder tmp;
  std::mt19937 rng(5);
  const fs::path path = tmp.path() / "fv.h5";
  const formats::ExplorationInfo info = shellInfo(PixelPrecision::F32);
  const std::vector<RgbaImage> first = randomLayers(rng, 3, 24, 6);
  formats::writeExploration(path, info, {{1, first}}, false);
  formats::writeExploration(path, info, {{2, randomLayers(rng, 3, 24, 6)}, {3, randomLayers(rng, 3, 24, 6)}}, true);
  {
    const formats::ExplorationReader r(path);
    EXPECT_EQ(r.info().dumps, (std::vector<std::uint64_t>{1, 2, 3}));
    for (int l = 0; l < 3; ++l) EXPECT_EQ(r.readLayer(0, l).pixels, first[static_cast<std::size_t>(l)].pixels);
  }
  KILN_EXPECT_THROW_WITH(formats::writeExploration(path, info, {{2, first}}, true), InvalidArgument,
                         HasSubstr("already holds dump 2"));
  formats::ExplorationInfo other = info;
  other.variable = "ENUC";
  KILN_EXPECT_THROW_WITH(formats::writeExploration(path, other, {{4, first}}, true), InvalidArgument,
                         HasSubstr("cannot append 'ENUC'"));
  const auto size = fs::file_size(path);
  {
    formats::ExplorationWriter interrupted(path, info, true);
    interrupted.add({4, first});
  }  // destroyed without commit, like a killed job
  EXPECT_EQ(fs::file_size(path), size);
  EXPECT_EQ(formats::ExplorationReader(path).info().dumps.size(), 3u);
  std::size_t leftovers = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(tmp.path())) ++leftovers;
  EXPECT_EQ(leftovers, 1u) << "no temporary file is left behind";
}

// explore build writes each layer as it is finished: layers in any order,
// one never given stays transparent, an abandoned step leaves no slot.
TEST(ExplorationFile, LayersOneAtATimeEqualWholeStepsAndAnAbandonedStepLeavesNoTrace) {
  TempFolder tmp;
  std::mt19937 rng(6);
  const formats::ExplorationInfo info = shellInfo(PixelPrecision::F32);
  const std::vector<RgbaImage> a = randomLayers(rng, 3, 24, 6), b = randomLayers(rng, 3, 24, 6);
  const fs::path path = tmp.path() / "fv.h5";
  {
    formats::ExplorationWriter w(path, info, false);
    w.beginStep(5);
    w.addLayer(2, a[2]);
    w.addLayer(0, a[0]);  // layer 1 never comes: no brick reached it
    w.endStep();
    w.beginStep(6);
    w.addLayer(0, b[0]);
    w.abandonStep();  // the step failed
    KILN_EXPECT_THROW_WITH(w.addLayer(0, b[0]), InvalidArgument, HasSubstr("outside a dump"));
    w.beginStep(7);
    KILN_EXPECT_THROW_WITH(w.addLayer(3, b[0]), InvalidArgument, HasSubstr("layer 3; the view has 3"));
    KILN_EXPECT_THROW_WITH(w.addLayer(1, RgbaImage(8, 6)), InvalidArgument, HasSubstr("a 8x6 layer; expected 24x6"));
    for (std::uint32_t l = 0; l < 3; ++l) w.addLayer(l, b[l]);
    w.endStep();
    w.commit();
  }
  const formats::ExplorationReader r(path);
  EXPECT_EQ(r.info().dumps, (std::vector<std::uint64_t>{5, 7}));
  EXPECT_EQ(r.readLayer(0, 0).pixels, a[0].pixels);
  EXPECT_EQ(r.readLayer(0, 2).pixels, a[2].pixels);
  EXPECT_EQ(r.readLayer(0, 1).pixels, RgbaImage(24, 6).pixels);
  for (int l = 0; l < 3; ++l) EXPECT_EQ(r.readLayer(1, l).pixels, b[static_cast<std::size_t>(l)].pixels);
}

TEST(ExplorationFile, ATruncatedOrForeignFileIsAClearError) {
  TempFolder tmp;
  std::mt19937 rng(6);
  const fs::path path = tmp.path() / "fv.h5";
  formats::writeExploration(path, shellInfo(PixelPrecision::F16), {{1, randomLayers(rng, 3, 24, 6)}}, false);
  fs::resize_file(path, fs::file_size(path) / 2);
  KILN_EXPECT_THROW_WITH(formats::ExplorationReader{path}, FormatError, HasSubstr(path.string()));
  { std::ofstream(tmp.path() / "x.h5") << "not hdf5"; }
  KILN_EXPECT_THROW_WITH(formats::ExplorationReader{tmp.path() / "x.h5"}, FormatError, HasSubstr("not an HDF5 file"));
  KILN_EXPECT_THROW_WITH(formats::ExplorationReader{tmp.path() / "none.h5"}, IoError, HasSubstr("no such"));
  // Export names its files after the variable: one that leaves the folder is refused.
  formats::ExplorationInfo climbing = shellInfo(PixelPrecision::F16);
  climbing.variable = "../../x";
  KILN_EXPECT_THROW_WITH(formats::writeExploration(tmp.path() / "up.h5", climbing, {{1, randomLayers(rng, 3, 24, 6)}}, false),
                         InvalidArgument, HasSubstr("variable '../../x' contains '/'"));
  EXPECT_FALSE(fs::exists(tmp.path() / "up.h5"));
}

TEST(ExplorationBuild, ShellsOfDemoDumpsRoundTripAndRangesMatchTheFinishedLayers) {
  TempFolder tmp;
  const std::vector<View> views = scenes::starViewGallery(16, 32);
  for (std::uint64_t d : {0, 1}) scenes::renderStarStep(tmp.path() / "dumps", d, 16, {{{0, 8, 16}, {0, 16}, {0, 16}}}, views, 1);
  BuildOptions b;
  b.dumpRoot = tmp.path() / "dumps";
  b.view = "star-shells";
  b.precision = PixelPrecision::F32;
  b.output = tmp.path() / "shells.h5";
  EXPECT_EQ(buildExploration(b).dumps, 2u);
  const formats::ExplorationReader r(b.output);
  EXPECT_EQ(r.info().layers(), 8);
  EXPECT_EQ(r.info().order, formats::LayerOrder::InsideOut);
  // Against the finish job's own layer images of the same dumps.
  finish::FinishOptions f;
  f.dumpRoot = b.dumpRoot;
  f.views = {"star-shells"};
  std::vector<RgbaImage> finished(8);
  f.onStep = [&](std::uint64_t dump, const std::vector<finish::FinishedImage>& images) {
    if (dump != 1) return;
    for (const auto& i : images) finished[*i.layer] = *i.image;
  };
  ASSERT_TRUE(finish::finishSpan(f).ok());
  for (int l = 0; l < 8; ++l) EXPECT_EQ(r.readLayer(1, l).pixels, finished[static_cast<std::size_t>(l)].pixels);
  const RgbaImage direct = compositeShellsDirectly(r, 1, 2, 6);
  EXPECT_LE(maxDifference(loadCompositor(r, 1).composite(2, 6), direct), 2.0f / 65535);
  float alpha = 0;
  for (const PremultipliedRgba& p : direct.pixels) alpha = std::max(alpha, p.a);
  EXPECT_GT(alpha, 0.05f) << "the shells hold something";
  // Appending the next dump.
  scenes::renderStarStep(b.dumpRoot, 2, 16, {{{0, 8, 16}, {0, 16}, {0, 16}}}, views, 1);
  b.append = true;
  b.dumps = finish::parseDumpSpan("2");
  EXPECT_EQ(buildExploration(b).dumps, 1u);
  EXPECT_EQ(formats::ExplorationReader(b.output).info().dumps, (std::vector<std::uint64_t>{0, 1, 2}));
}

// A step that fails after some of its layers went into the file leaves no
// trace, and a build where no step finishes publishes nothing.
TEST(ExplorationBuild, AStepFailingMidwayIsDroppedAndNothingIsPublishedWithoutADump) {
  TempFolder tmp;
  const std::vector<View> views = scenes::starViewGallery(16, 32);
  scenes::renderStarStep(tmp.path() / "dumps", 0, 16, {{{0, 8, 16}, {0, 16}, {0, 16}}}, views, 1);
  // Damage the last layer of the shell view in one file: layers 0..6 finish first.
  const fs::path file = formats::listDumpFiles(tmp.path() / "dumps", 0).front();
  std::uint32_t shellView = 0;
  for (const View& v : views)
    if (v.name == "star-shells") shellView = v.id;
  std::uint64_t at = 0;
  {
    const formats::DumpReader reader(file);
    for (const formats::IndexEntry& e : reader.index())
      if (e.type == formats::RecordType::Partial && e.viewId == shellView && e.layer == 7) at = e.offset + e.length / 2;
  }
  ASSERT_GT(at, 0u);
  {
    std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(static_cast<std::streamoff>(at));
    const char byte = static_cast<char>(f.get() ^ 0x5a);
    f.seekp(static_cast<std::streamoff>(at));
    f.put(byte);
  }
  BuildOptions b;
  b.dumpRoot = tmp.path() / "dumps";
  b.view = "star-shells";
  b.output = tmp.path() / "shells.h5";
  // The message starts with its subject, the file that was not written.
  KILN_EXPECT_THROW_WITH(buildExploration(b), Error, StartsWith(b.output.string() + ": not written: no dump"),
                         HasSubstr("layer 7"));
  EXPECT_FALSE(fs::exists(b.output));
  b.view.clear();
  KILN_EXPECT_THROW_WITH(buildExploration(b), InvalidArgument, StartsWith(b.output.string() + ": no view given"));
}

TEST(ExplorationExport, WritesEveryRangeAsImagesAndMovies) {
  TempFolder tmp;
  std::mt19937 rng(8);
  formats::ExplorationInfo info = shellInfo(PixelPrecision::U16, 4);
  info.view.width = 32, info.view.height = 8;
  const fs::path file = tmp.path() / "fv.h5";
  formats::writeExploration(file, info, {{3, randomLayers(rng, 4, 32, 8)}, {4, randomLayers(rng, 4, 32, 8)}}, false);
  const formats::ExplorationReader r(file);
  ExportOptions all;
  all.output = tmp.path() / "all";
  const ExportSummary s = exportSequences(r, all);
  EXPECT_EQ(s.ranges, 10u);       // 4 shells: 4 * 5 / 2
  EXPECT_EQ(s.images, 2u * 10u);  // every range of both dumps
  // An exported image is the range composite over the background, rounded once.
  RgbaImage expected = compositeShellsDirectly(r, 1, 1, 2);
  finish::finishOverBackground(r.info().view, expected);
  EXPECT_LE(maxDifference(formats::readImage(all.output / "FV.s01-02.000004.png"), expected), 0.5f / 255 + 2.0f / 65535);
#if KILN_HAVE_FFMPEG
  ExportOptions movies;
  movies.output = tmp.path() / "movies";
  movies.ranges = {{0, 3}, {2, 2}};
  movies.images = false;
  movies.movieExtension = "mkv";
  EXPECT_EQ(exportSequences(r, movies).movies, 2u);
  EXPECT_EQ(formats::decodeMovie(movies.output / "FV.s00-03.mkv").frames.size(), 2u);
#endif
  ExportOptions bad;
  bad.output = tmp.path() / "bad";
  bad.ranges = {{0, 9}};
  KILN_EXPECT_THROW_WITH(exportSequences(r, bad), InvalidArgument, HasSubstr("shells 0:9"));
}

TEST(ExplorationOrder, OutsideInViewsCompositeOuterShellsFirst) {
  formats::ExplorationInfo info = shellInfo(PixelPrecision::F16, 4);
  info.view.camera.eye = {3, 0, 0};
  EXPECT_EQ(formats::layerOrderOf(info.view), formats::LayerOrder::OutsideIn);
  info.order = formats::LayerOrder::OutsideIn;
  EXPECT_EQ(frontToBackRange(info, 0, 1), (std::pair{2, 3}));
  EXPECT_EQ(frontToBackRange(info, 1, 3), (std::pair{0, 2}));
  KILN_EXPECT_THROW_WITH(frontToBackRange(info, 2, 4), InvalidArgument, HasSubstr("shells 2:4"));
}

}  // namespace
}  // namespace kiln::explore
