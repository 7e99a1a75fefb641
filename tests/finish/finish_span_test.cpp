// SPDX-License-Identifier: Apache-2.0
// The finish job on real dumps of the demo star: images on disk equal the
// in-memory composite; reruns keep complete images; a corrupted, truncated or
// missing dump fails its step with a message naming the file, and nothing of
// that step (not even a temporary file) is left in the output folder.
#include "kiln_test.h"

#include <fstream>

#include <fmt/format.h>

#include "kiln/core/error.h"
#include "kiln/core/output_names.h"
#include "kiln/finish/composite.h"
#include "kiln/finish/finish_span.h"
#include "kiln/formats/dump.h"
#include "kiln/formats/image_io.h"
#include "kiln/scenes/star_run.h"

namespace kiln::finish {
namespace {

using kiln::testing::TempFolder;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

constexpr int kGrid = 16;
const scenes::AxisCuts kCuts{{{0, 7, 16}, {0, 16}, {0, 5, 16}}};  // 4 uneven bricks

struct Fixture {
  Fixture() {
    views = scenes::starViews(kGrid, 32, 24);
    for (std::uint64_t d : {3, 4, 5}) scenes::renderStarStep(dumps, d, kGrid, kCuts, views, 1);
  }
  FinishOptions options(std::vector<std::string> extensions = {"png"}) const {
    FinishOptions o;
    o.dumpRoot = dumps;
    o.outputFolder = images;
    o.extensions = std::move(extensions);
    return o;
  }
  TempFolder tmp;
  fs::path dumps = tmp.path() / "dumps";
  fs::path images = tmp.path() / "images";
  std::vector<View> views;
};

std::vector<std::string> filesIn(const fs::path& folder) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(folder, ec)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

TEST(FinishSpan, WritesEveryViewOfEveryStepMatchingTheInMemoryComposite) {
  Fixture f;
  const FinishSummary s = finishSpan(f.options({"png", "ppm", "exr"}));
  ASSERT_TRUE(s.ok()) << s.failures.front();
  EXPECT_EQ(s.stepsFinished, 3);
  EXPECT_EQ(s.imagesWritten, 3 * 2 * 3);
  EXPECT_EQ(filesIn(f.images).size(), 18u);

  std::vector<DumpFile> files;
  for (const fs::path& p : formats::listDumpFiles(f.dumps, 4)) files.push_back({p, formats::readDumpFile(p)});
  const AssembledStep step = assembleStep(4, files);
  const View& view = step.views.at(0);
  const RgbaImage expected = finishView(view, step.partials.at(0));
  const RgbaImage png = formats::readImage(f.images / (outputStem(view, 4) + ".png"));
  const RgbaImage exr = formats::readImage(f.images / (outputStem(view, 4) + ".exr"));
  EXPECT_LE(kiln::testing::maxDifference(png, expected), 0.5f / 255 + 1e-6f);
  EXPECT_LE(kiln::testing::maxDifference(exr, expected), 1e-3f);
  // The star is there: the centre is bright and opaque, the corner is background.
  EXPECT_GT(expected.at(16, 12).r, 0.5f);
  EXPECT_EQ(expected.at(0, 0), view.background);
}

TEST(FinishSpan, RerunKeepsCompleteImagesUnlessOverwriting) {
  Fixture f;
  ASSERT_TRUE(finishSpan(f.options()).ok());
  const FinishSummary again = finishSpan(f.options());
  EXPECT_EQ(again.imagesWritten, 0);
  EXPECT_EQ(again.imagesKept, 6);
  FinishOptions o = f.options();
  o.overwrite = true;
  o.dumps = parseDumpSpan("4");
  EXPECT_EQ(finishSpan(o).imagesWritten, 2);
}

TEST(FinishSpan, CorruptedDumpFailsItsStepOnlyAndNamesTheFile) {
  Fixture f;
  const fs::path bad = formats::dumpFilePath(f.dumps, 4, 2);
  {
    std::fstream io(bad, std::ios::in | std::ios::out | std::ios::binary);
    io.seekp(300);
    io.put('\x7f');
  }
  const FinishSummary s = finishSpan(f.options());
  ASSERT_EQ(s.failures.size(), 2u);  // a view record: both views of the step fail, each named
  for (const std::string& failure : s.failures) {
    EXPECT_THAT(failure, HasSubstr(bad.string()));
    EXPECT_THAT(failure, HasSubstr("checksum mismatch"));
  }
  EXPECT_THAT(s.failures[0], HasSubstr("dump 4 view 0 'star'"));
  EXPECT_THAT(s.failures[1], HasSubstr("dump 4 view 1 'star-top'"));
  EXPECT_EQ(s.stepsFinished, 2);
  EXPECT_EQ(filesIn(f.images), (std::vector<std::string>{"star-top.000003.png", "star-top.000005.png",
                                                         "star.000003.png", "star.000005.png"}));
}

TEST(FinishSpan, TruncatedDumpIsReported) {
  Fixture f;
  const fs::path bad = formats::dumpFilePath(f.dumps, 3, 0);
  fs::resize_file(bad, fs::file_size(bad) / 2);
  const FinishSummary s = finishSpan(f.options());
  ASSERT_EQ(s.failures.size(), 2u);
  EXPECT_THAT(s.failures[0], HasSubstr(bad.string()));
  EXPECT_THAT(s.failures[0], HasSubstr("truncated"));
  EXPECT_FALSE(fs::exists(f.images / "star.000003.png"));
}

TEST(FinishSpan, MissingRankFileIsNamed) {
  Fixture f;
  fs::remove(formats::dumpFilePath(f.dumps, 5, 1));
  const FinishSummary s = finishSpan(f.options());
  ASSERT_EQ(s.failures.size(), 2u);
  EXPECT_THAT(s.failures[0], HasSubstr("dump 5 view 0 'star': 1 of 4 writers' files are missing (writers 1)"));
  EXPECT_FALSE(fs::exists(f.images / "star.000005.png"));
}

// A layer lacking a brick another layer has is a hole no loss record
// names: the item fails, naming the layer and the brick, and writes nothing.
TEST(FinishSpan, ALayerMissingABricksPartialIsNamed) {
  Fixture f;
  std::uint32_t dropped = 0;
  bool first = true;
  for (const fs::path& path : formats::listDumpFiles(f.dumps, 4)) {
    formats::DumpContents c = formats::readDumpFile(path);
    for (View& v : c.views) v.shellRadii = {0.5, 1, 2};  // two layers
    const std::size_t n = c.partials.size();
    for (std::size_t i = 0; i < n; ++i) {
      if (first && c.partials[i].viewId == c.views[0].id) {  // one brick's second layer of the first view is lost
        dropped = c.partials[i].brickId, first = false;
        continue;
      }
      PartialPlane shell = c.partials[i];
      shell.layer = 1;
      c.partials.push_back(shell);
    }
    formats::writeDumpFile(path, c);
  }
  FinishOptions o = f.options();
  o.dumps = parseDumpSpan("4");
  const FinishSummary s = finishSpan(o);
  ASSERT_EQ(s.failures.size(), 1u);
  EXPECT_THAT(s.failures[0], HasSubstr(fmt::format("layer 1 lacks the partials of bricks {}", dropped)));
  EXPECT_EQ(filesIn(f.images), (std::vector<std::string>{"star-top.layer00.000004.png", "star-top.layer01.000004.png"}));
}

TEST(FinishSpan, LayeredViewsAreFinishedPerLayer) {
  Fixture f;
  // Give every partial of dump 4 a second layer (a shell), dimmed to half.
  for (const fs::path& path : formats::listDumpFiles(f.dumps, 4)) {
    formats::DumpContents c = formats::readDumpFile(path);
    for (View& v : c.views) v.shellRadii = {0.5, 1, 2};  // two layers
    const std::size_t n = c.partials.size();
    for (std::size_t i = 0; i < n; ++i) {
      PartialPlane shell = c.partials[i];
      shell.layer = 1;
      for (auto& p : shell.pixels) p = {0.5f * p.r, 0.5f * p.g, 0.5f * p.b, 0.5f * p.a};
      c.partials.push_back(shell);
    }
    formats::writeDumpFile(path, c);
  }
  FinishOptions o = f.options({"png", "exr"});
  o.dumps = parseDumpSpan("4");
  ASSERT_TRUE(finishSpan(o).ok());
  EXPECT_EQ(filesIn(f.images),
            (std::vector<std::string>{"star-top.layer00.000004.exr", "star-top.layer00.000004.png",
                                      "star-top.layer01.000004.exr", "star-top.layer01.000004.png",
                                      "star.layer00.000004.exr", "star.layer00.000004.png", "star.layer01.000004.exr",
                                      "star.layer01.000004.png"}));

  // Each layer's image is the composite of that layer's partials alone, read
  // back from the dumps here: shell layers keep their alpha (no background).
  std::vector<DumpFile> files;
  for (const fs::path& p : formats::listDumpFiles(f.dumps, 4)) files.push_back({p, formats::readDumpFile(p)});
  const AssembledStep step = assembleStep(4, files);
  ASSERT_EQ(step.views.size(), 2u);
  for (const auto& [id, view] : step.views) {
    std::vector<RgbaImage> layers;
    for (std::uint32_t layer : {0u, 1u}) {
      std::vector<PartialPlane> own;
      for (const PartialPlane& p : step.partials.at(id))
        if (p.layer == layer) own.push_back(p);
      ASSERT_EQ(own.size(), 4u) << view.name << " layer " << layer;  // one per brick
      RgbaImage expected = compositeView(view, MemoryFeed(own));
      scrubForAlpha(expected);
      const std::string stem = outputStem(view, "000004", layer);
      const RgbaImage png = formats::readImage(f.images / (stem + ".png"));
      const RgbaImage exr = formats::readImage(f.images / (stem + ".exr"));
      // 8-bit straight alpha: half a step in colour and half in alpha.
      EXPECT_LE(kiln::testing::maxDifference(png, expected), 1.0f / 255 + 1e-6f) << stem;
      EXPECT_LE(kiln::testing::maxDifference(exr, expected), 1e-3f) << stem;
      // No background: the corner is transparent in every layer.
      EXPECT_EQ(exr.at(0, 0), (PremultipliedRgba{0, 0, 0, 0})) << stem;
      layers.push_back(expected);
    }
    // The layers differ (layer 1 is dimmed), so each file holds its own layer.
    EXPECT_GT(kiln::testing::maxDifference(layers[0], layers[1]), 0.1f) << view.name;
  }
}

TEST(FinishSpan, UnknownFormatIsRejectedBeforeAnyWork) {
  Fixture f;
  KILN_EXPECT_THROW_WITH(finishSpan(f.options({"png", "gif"})), InvalidArgument, HasSubstr("'gif'"));
  EXPECT_FALSE(fs::exists(f.images));
}

TEST(FinishSpan, UnwritableOutputFailsCleanly) {
  Fixture f;
  { std::ofstream(f.tmp.path() / "blocker") << "x"; }
  FinishOptions o = f.options();
  o.outputFolder = f.tmp.path() / "blocker" / "images";
  const FinishSummary s = finishSpan(o);
  EXPECT_EQ(s.failures.size(), 6u);  // every (dump, view) item
  EXPECT_EQ(s.itemsFailed, 6);
  EXPECT_THAT(s.failures[0], HasSubstr("blocker"));
}

}  // namespace
}  // namespace kiln::finish

namespace kiln::finish {
namespace {

TEST(DumpSpan, ParsesRangesStepsAndOpenEnds) {
  const DumpSpan s = parseDumpSpan("10:40:10");
  EXPECT_TRUE(s.contains(10) && s.contains(20) && s.contains(40));
  EXPECT_FALSE(s.contains(15) || s.contains(50) || s.contains(0));
  EXPECT_TRUE(parseDumpSpan("7").contains(7));
  EXPECT_FALSE(parseDumpSpan("7").contains(8));
  EXPECT_TRUE(parseDumpSpan(":5").contains(0));
  EXPECT_TRUE(parseDumpSpan("5:").contains(500));
  for (const char* bad : {"5:3", "a:b", "1:2:0", "1:2:3:4"})
    KILN_EXPECT_THROW_WITH(parseDumpSpan(bad), InvalidArgument, HasSubstr(fmt::format("dump span '{}'", bad)));
}

TEST(FinishSpan, DumpsWithAStepAndAViewListSelectTheWork) {
  Fixture f;
  FinishOptions o = f.options();
  o.dumps = parseDumpSpan("3:5:2");
  o.views = {"star-top"};
  const FinishSummary s = finishSpan(o);
  ASSERT_TRUE(s.ok()) << s.failures.front();
  EXPECT_EQ(filesIn(f.images), (std::vector<std::string>{"star-top.000003.png", "star-top.000005.png"}));
  o.views = {"nope"};
  const FinishSummary bad = finishSpan(o);
  ASSERT_EQ(bad.failures.size(), 2u);
  EXPECT_THAT(bad.failures[0], HasSubstr("dump 3: no view 'nope'; it has star, star-top"));
}

TEST(FinishSpan, RerunSkipsImagesNewerThanTheirDumpsAndRedoesStaleOnes) {
  Fixture f;
  ASSERT_TRUE(finishSpan(f.options()).ok());
  const FinishSummary again = finishSpan(f.options());
  EXPECT_EQ(again.itemsSkipped, 6);
  EXPECT_EQ(again.imagesWritten, 0);
  // A dump republished after its images: its step is finished again.
  const auto later = fs::last_write_time(f.images / "star.000004.png") + std::chrono::seconds(5);
  for (const fs::path& p : formats::listDumpFiles(f.dumps, 4)) fs::last_write_time(p, later);
  const FinishSummary stale = finishSpan(f.options());
  EXPECT_EQ(stale.itemsFinished, 2);
  EXPECT_EQ(stale.itemsSkipped, 4);
}

TEST(FinishSpan, SharesSplitTheItemsDisjointlyAndCompletely) {
  Fixture f;
  const std::vector<WorkItem> items = planSpan(f.options());
  ASSERT_EQ(items.size(), 6u);
  for (unsigned count : {1u, 2u, 4u, 7u}) {
    std::vector<int> seen(items.size(), 0);
    for (unsigned i = 0; i < count; ++i)
      for (std::size_t k : itemsOfShare(items, {i, count})) seen[k]++;
    EXPECT_TRUE(std::all_of(seen.begin(), seen.end(), [](int n) { return n == 1; })) << count << " shares";
  }
  // The most shares a count holds: one item each to the first, no memory
  // for the rest (a load per share was 32 GB here).
  EXPECT_EQ(itemsOfShare(items, {5, 4294967295u}).size(), 1u);
  EXPECT_TRUE(itemsOfShare(items, {4294967294u, 4294967295u}).empty());
  // Share images together equal the single job's.
  FinishOptions o = f.options();
  o.share = {0, 2};
  const FinishSummary a = finishSpan(o);
  o.share = {1, 2};
  const FinishSummary b = finishSpan(o);
  EXPECT_EQ(a.imagesWritten + b.imagesWritten, 6);
  EXPECT_GT(a.imagesWritten, 0);
  EXPECT_GT(b.imagesWritten, 0);
  EXPECT_EQ(filesIn(f.images).size(), 6u);
}

TEST(FinishSpan, SixteenBitPngKeepsLowAlphaColourAndLayersKeepAlpha) {
  Fixture f;
  FinishOptions o = f.options();
  o.pngBits = 16;
  o.dumps = parseDumpSpan("4");
  ASSERT_TRUE(finishSpan(o).ok());
  // The file holds straight colour at 16 bits: back as premultiplied it is
  // the composite within a 16-bit step.
  std::vector<DumpFile> files;
  for (const fs::path& p : formats::listDumpFiles(f.dumps, 4)) files.push_back({p, formats::readDumpFile(p)});
  const AssembledStep step = assembleStep(4, files);
  const RgbaImage expected = finishView(step.views.at(0), step.partials.at(0));
  const RgbaImage got = formats::readImage(f.images / "star.000004.png");
  for (std::size_t i = 0; i < got.pixels.size(); ++i) {
    ASSERT_NEAR(got.pixels[i].r, expected.pixels[i].r, 2.0 / 65535);
    ASSERT_NEAR(got.pixels[i].a, expected.pixels[i].a, 1.0 / 65535);
  }
  // A faint straight-alpha pixel: colour survives 8-bit alpha of 3/255.
  RgbaImage faint(2, 1);
  faint.pixels = {{0.6f * 3 / 255, 0.2f * 3 / 255, 0, 3.0f / 255}, {0, 0, 0, 0}};
  formats::writeImage(f.tmp.path() / "faint.png", faint);
  const RgbaImage back = formats::readImage(f.tmp.path() / "faint.png");
  EXPECT_NEAR(back.pixels[0].r / back.pixels[0].a, 0.6, 0.5 / 255);
  EXPECT_NEAR(back.pixels[0].g / back.pixels[0].a, 0.2, 0.5 / 255);
  EXPECT_EQ(back.pixels[1], (PremultipliedRgba{0, 0, 0, 0}));
}

TEST(FinishSpan, TilesAndOutputPatternsNameEveryPiece) {
  Fixture f;
  // Re-publish dump 3 with a pattern in the views, as a solver would set it.
  for (const fs::path& path : formats::listDumpFiles(f.dumps, 3)) {
    formats::DumpContents c = formats::readDumpFile(path);
    for (View& v : c.views) v.outputPattern = "{view}/{dump}";
    formats::writeDumpFile(path, c);
  }
  FinishOptions o = f.options();
  o.dumps = parseDumpSpan("3");
  o.tilesRight = 2;
  o.tilesDown = 2;
  ASSERT_TRUE(finishSpan(o).ok());
  EXPECT_EQ(filesIn(f.images / "star"),
            (std::vector<std::string>{"000003.png", "000003.tile0x0.png", "000003.tile0x1.png", "000003.tile1x0.png",
                                      "000003.tile1x1.png"}));
  const RgbaImage whole = formats::readImage(f.images / "star" / "000003.png");
  const RgbaImage tile = formats::readImage(f.images / "star" / "000003.tile1x1.png");
  EXPECT_EQ(tile.width, whole.width - whole.width / 2);
  EXPECT_EQ(tile.at(0, 0), whole.at(whole.width / 2, whole.height / 2));
}

TEST(FinishSpan, CompositingTreesWriteTheFlatImages) {
  Fixture f;
  FinishOptions flat = f.options();
  flat.dumps = parseDumpSpan("5");
  ASSERT_TRUE(finishSpan(flat).ok());
  FinishOptions tree = flat;
  tree.fanIn = 2;
  tree.outputFolder = f.tmp.path() / "tree";
  tree.extensions = {"png"};
  ASSERT_TRUE(finishSpan(tree).ok());
  EXPECT_EQ(formats::readImage(f.images / "star.000005.png").pixels,
            formats::readImage(tree.outputFolder / "star.000005.png").pixels);
}

}  // namespace
}  // namespace kiln::finish

namespace kiln::finish {
namespace {

TEST(FinishSpan, BandsOfRowsWriteTheSameImagesAsWholeTargets) {
  Fixture f;
  FinishOptions whole = f.options({"png", "exr"});
  whole.dumps = parseDumpSpan("4");
  ASSERT_TRUE(finishSpan(whole).ok());
  FinishOptions bands = whole;
  bands.bandRows = 5;  // 24 rows: bands of 5, 5, 5, 5, 4
  bands.outputFolder = f.tmp.path() / "bands";
  const FinishSummary s = finishSpan(bands);
  ASSERT_TRUE(s.ok()) << s.failures.front();
  EXPECT_EQ(s.imagesWritten, 4);
  for (const char* name : {"star.000004.png", "star.000004.exr", "star-top.000004.png"})
    EXPECT_EQ(formats::readImage(f.images / name).pixels, formats::readImage(bands.outputFolder / name).pixels) << name;
  bands.tilesRight = 2;
  KILN_EXPECT_THROW_WITH(finishSpan(bands), InvalidArgument, HasSubstr("--band-rows"));
}

}  // namespace
}  // namespace kiln::finish
