// SPDX-License-Identifier: Apache-2.0
// Following a running simulation: a writer thread publishes steps one by one
// while followDumps finishes each as it completes, keeps "latest" current,
// and stops at the end marker; a stop flag ends it early.
#include "kiln_test.h"

#include <algorithm>
#include <thread>

#include "kiln/core/error.h"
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
  const FinishSummary stopped = followDumps(o);  // returns at once, having finished nothing
  EXPECT_TRUE(stopped.ok());
  EXPECT_EQ(stopped.imagesWritten, 0);
  EXPECT_FALSE(fs::exists(o.finish.outputFolder / "star.000000.png"));
}

// Options no step could be finished with are refused before the first
// step arrives, not minutes later when it does; a root not there yet is
// said once, and a step folder without files is reported as such.
TEST(Follow, BadOptionsFailAtOnceAndAMissingRootIsSaid) {
  TempFolder tmp;
  FollowOptions o;
  o.finish.dumpRoot = tmp.path() / "not-yet";
  o.finish.outputFolder = tmp.path() / "images";
  std::atomic<bool> stop{false};
  o.stop = &stop;
  {
    std::atomic<bool> refused{false};
    std::thread guard([&] {  // a follow that waits instead of refusing fails the test instead of hanging it
      for (int i = 0; i < 200 && !refused; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
      stop = true;
    });
    o.finish.extensions = {"gif"};
    KILN_EXPECT_THROW_WITH(followDumps(o), InvalidArgument, ::testing::HasSubstr("image format 'gif' is unknown"));
    o.finish.extensions = {"png"};
    o.pollSeconds = 0;
    KILN_EXPECT_THROW_WITH(followDumps(o), InvalidArgument, ::testing::HasSubstr("--poll 0: expected seconds"));
    refused = true;
    guard.join();
    stop = false;
  }
  o.pollSeconds = 0.01;
  std::vector<std::string> lines;
  o.log = [&](const std::string& line) { lines.push_back(line); };
  std::thread later([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    fs::create_directories(formats::dumpStepFolder(o.finish.dumpRoot, 4));  // a step begun, no file yet
    formats::writeEndMarker(o.finish.dumpRoot, 4);
  });
  const FinishSummary s = followDumps(o);
  later.join();
  EXPECT_EQ(std::count_if(lines.begin(), lines.end(),
                          [](const std::string& l) { return l.find("is not there yet") != std::string::npos; }),
            1);
  ASSERT_EQ(s.failures.size(), 1u);
  EXPECT_THAT(s.failures[0], ::testing::HasSubstr("dump 4: incomplete when the run ended (no files yet in"));
}

// A span with a last dump ends there, whether or not the run writes an end marker.
TEST(Follow, ABoundedSpanStopsAtItsLastDump) {
  TempFolder tmp;
  const fs::path dumps = tmp.path() / "dumps";
  for (std::uint64_t d = 0; d < 3; ++d)
    scenes::renderStarStep(dumps, d, 16, {{{0, 16}, {0, 16}, {0, 16}}}, scenes::starViews(16, 16, 16), 1);
  FollowOptions o;
  o.finish.dumpRoot = dumps;
  o.finish.outputFolder = tmp.path() / "images";
  o.finish.dumps = parseDumpSpan("0:1");
  o.pollSeconds = 0.01;
  std::vector<std::string> lines;
  o.log = [&](const std::string& line) { lines.push_back(line); };
  std::atomic<bool> stop{false};
  o.stop = &stop;
  std::thread guard([&] {  // a follow that does not stop fails the test instead of hanging it
    for (int i = 0; i < 500 && !stop; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    stop = true;
  });
  const FinishSummary s = followDumps(o);
  const bool stoppedByGuard = stop.exchange(true);
  guard.join();
  EXPECT_FALSE(stoppedByGuard) << "the follow did not stop at the span's last dump";
  EXPECT_TRUE(s.ok());
  EXPECT_EQ(s.imagesWritten, 2 * 2);
  EXPECT_FALSE(fs::exists(o.finish.outputFolder / "star.000002.png"));
  EXPECT_THAT(lines.back(), ::testing::HasSubstr("every dump of the span up to 1 is done"));
}

}  // namespace
}  // namespace kiln::jobs
