// SPDX-License-Identifier: Apache-2.0
// Following a running simulation: a writer thread publishes steps one by one
// while followDumps finishes each as it completes, keeps "latest" current,
// and stops at the end marker; a stop flag ends it early.
#include "kiln_test.h"

#include <thread>

#include "kiln/jobs/follow.h"
#include "kiln/formats/dump.h"
#include "kiln/formats/image_io.h"
#include "kiln/scenes/star_run.h"

namespace kiln::jobs {
using namespace kiln::finish;
namespace {

using kiln::testing::TempFolder;
namespace fs = std::filesystem;

TEST(Follow, FinishesStepsAsTheyArePublishedAndStopsAtTheEndMarker) {
  TempFolder tmp;
  const fs::path dumps = tmp.path() / "dumps", images = tmp.path() / "images", staging = tmp.path() / "staging";
  const std::vector<View> views = scenes::starViews(16, 24, 16);
  const scenes::AxisCuts cuts{{{0, 8, 16}, {0, 16}, {0, 16}}};
  // Rendered elsewhere first, then published file by file (rename), as a solver does.
  for (std::uint64_t d = 0; d < 3; ++d) scenes::renderStarStep(staging, d, 16, cuts, views, 1);
  std::thread solver([&] {
    for (std::uint64_t d = 0; d < 3; ++d) {
      for (std::uint32_t w = 0; w < 2; ++w) {
        fs::create_directories(formats::dumpStepFolder(dumps, d));
        fs::rename(formats::dumpFilePath(staging, d, w), formats::dumpFilePath(dumps, d, w));
        std::this_thread::sleep_for(std::chrono::milliseconds(60));
      }
    }
    formats::writeEndMarker(dumps, 2);
  });
  FollowOptions o;
  o.finish.dumpRoot = dumps;
  o.finish.outputFolder = images;
  o.pollSeconds = 0.02;
  std::vector<std::string> lines;
  o.log = [&](const std::string& line) { lines.push_back(line); };
  const FinishSummary s = followDumps(o);
  solver.join();
  ASSERT_TRUE(s.ok()) << s.failures.front();
  EXPECT_EQ(s.imagesWritten, 3 * 2);
  for (const char* name : {"star.000000.png", "star.000002.png", "star-top.latest.png", "star.latest.png"})
    EXPECT_TRUE(fs::exists(images / name)) << name;
  EXPECT_EQ(formats::readImage(images / "star.latest.png").pixels,
            formats::readImage(images / "star.000002.png").pixels);
  EXPECT_THAT(lines.back(), ::testing::HasSubstr("the run ended at dump 2"));
}

TEST(Follow, ReportsStepsIncompleteAtTheEndAndStopsOnRequest) {
  TempFolder tmp;
  const fs::path dumps = tmp.path() / "dumps";
  scenes::renderStarStep(dumps, 0, 16, {{{0, 8, 16}, {0, 16}, {0, 16}}}, scenes::starViews(16, 16, 16), 1);
  fs::remove(formats::dumpFilePath(dumps, 0, 1));
  formats::writeEndMarker(dumps, 0);
  FollowOptions o;
  o.finish.dumpRoot = dumps;
  o.finish.outputFolder = tmp.path() / "images";
  const FinishSummary s = followDumps(o);
  ASSERT_EQ(s.failures.size(), 1u);
  EXPECT_THAT(s.failures[0], ::testing::HasSubstr("dump 0: incomplete when the run ended (1 of 2 files"));

  fs::remove(formats::endMarkerPath(dumps));
  std::atomic<bool> stop{true};
  o.stop = &stop;
  EXPECT_TRUE(followDumps(o).ok());  // returns at once
}

}  // namespace
}  // namespace kiln::jobs
