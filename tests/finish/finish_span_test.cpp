// SPDX-License-Identifier: Apache-2.0
// The finish job on real dumps of the demo star: images on disk equal the
// in-memory composite; reruns keep complete images; a corrupted, truncated or
// missing dump fails its step with a message naming the file, and nothing of
// that step (not even a temporary file) is left in the output folder.
#include "test_util.h"

#include <fstream>

#include "kiln/core/error.h"
#include "kiln/finish/finish_span.h"
#include "kiln/formats/dump.h"
#include "kiln/formats/image_io.h"
#include "kiln/jobs/demo.h"

namespace kiln::finish {
namespace {

using kiln::testing::TempFolder;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

constexpr int kGrid = 16;
const jobs::AxisCuts kCuts{{{0, 7, 16}, {0, 16}, {0, 5, 16}}};  // 4 uneven bricks

struct Fixture {
  Fixture() {
    views = jobs::demoViews(kGrid, 32, 24);
    for (std::uint64_t d : {3, 4, 5}) jobs::renderDemoStep(dumps, d, kGrid, kCuts, views, 1);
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
  const RgbaImage png = formats::readImage(f.images / imageFileName(view, 4, "png"));
  const RgbaImage exr = formats::readImage(f.images / imageFileName(view, 4, "exr"));
  EXPECT_LE(kiln::testing::maxChannelDifference(png, expected), 0.5f / 255 + 1e-6f);
  EXPECT_LE(kiln::testing::maxChannelDifference(exr, expected), 1e-3f);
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
  o.firstDump = 4;
  o.lastDump = 4;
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
  ASSERT_EQ(s.failures.size(), 1u);
  EXPECT_THAT(s.failures[0], HasSubstr(bad.string()));
  EXPECT_THAT(s.failures[0], HasSubstr("checksum mismatch"));
  EXPECT_EQ(s.stepsFinished, 2);
  EXPECT_EQ(filesIn(f.images), (std::vector<std::string>{"star-top.000003.png", "star-top.000005.png",
                                                         "star.000003.png", "star.000005.png"}));
}

TEST(FinishSpan, TruncatedDumpIsReported) {
  Fixture f;
  const fs::path bad = formats::dumpFilePath(f.dumps, 3, 0);
  fs::resize_file(bad, fs::file_size(bad) / 2);
  const FinishSummary s = finishSpan(f.options());
  ASSERT_EQ(s.failures.size(), 1u);
  EXPECT_THAT(s.failures[0], HasSubstr(bad.string()));
  EXPECT_THAT(s.failures[0], HasSubstr("truncated"));
  EXPECT_FALSE(fs::exists(f.images / "star.000003.png"));
}

TEST(FinishSpan, MissingRankFileIsNamed) {
  Fixture f;
  fs::remove(formats::dumpFilePath(f.dumps, 5, 1));
  const FinishSummary s = finishSpan(f.options());
  ASSERT_EQ(s.failures.size(), 1u);
  EXPECT_THAT(s.failures[0], HasSubstr("dump 5: 1 of 4 writers' files are missing (writers 1)"));
  EXPECT_FALSE(fs::exists(f.images / "star.000005.png"));
}

TEST(FinishSpan, LayeredViewsAreFinishedPerLayer) {
  Fixture f;
  // Give every partial of dump 4 a second layer (a shell), dimmed to half.
  for (const fs::path& path : formats::listDumpFiles(f.dumps, 4)) {
    formats::DumpContents c = formats::readDumpFile(path);
    const std::size_t n = c.partials.size();
    for (std::size_t i = 0; i < n; ++i) {
      PartialPlane shell = c.partials[i];
      shell.layer = 1;
      for (auto& p : shell.pixels) p = {0.5f * p.r, 0.5f * p.g, 0.5f * p.b, 0.5f * p.a};
      c.partials.push_back(shell);
    }
    formats::writeDumpFile(path, c);
  }
  FinishOptions o = f.options();
  o.firstDump = o.lastDump = 4;
  ASSERT_TRUE(finishSpan(o).ok());
  EXPECT_EQ(filesIn(f.images), (std::vector<std::string>{"star-top.layer00.000004.png", "star-top.layer01.000004.png",
                                                         "star.layer00.000004.png", "star.layer01.000004.png"}));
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
