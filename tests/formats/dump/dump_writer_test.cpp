// SPDX-License-Identifier: Apache-2.0
// The background dump writer: steps land on disk complete and in full; a
// failed write (unwritable folder, a full disk simulated with RLIMIT_FSIZE)
// comes back as a status and a log line, never as a crash, and the files
// already published stay valid.
#include "kiln_test.h"

#include <csignal>
#include <fstream>
#include <sys/resource.h>

#include "kiln/formats/dump.h"
#include "kiln/formats/dump_writer.h"

namespace kiln::formats {
namespace {

using kiln::testing::TempFolder;
using ::testing::HasSubstr;

DumpContents stepOf(std::uint64_t dump, int pixels) {
  DumpContents c;
  c.header.dumpNumber = dump;
  View v;
  v.width = pixels;
  v.height = 16;
  v.precision = PixelPrecision::F32;
  c.views = {v};
  PartialPlane p;
  p.rect = {0, 0, pixels, 16};
  for (int i = 0; i < p.rect.area(); ++i) {
    // Noise-like values that do not compress: the file size follows the pixel count.
    const float f = static_cast<float>((i * 2654435761u) % 1000u) / 1000.0f;
    p.pixels.push_back({f * 0.5f, f * 0.25f, f * 0.1f, f});
  }
  c.partials = {p};
  return c;
}

TEST(DumpWriter, WritesEveryStepInTheBackground) {
  TempFolder tmp;
  DumpWriterOptions o;
  o.root = tmp.path();
  o.writerIndex = 2;
  o.writerCount = 3;
  o.queueDepth = 1;
  DumpWriter writer(o);
  for (std::uint64_t d = 0; d < 6; ++d) EXPECT_TRUE(writer.submit(stepOf(d, 32)).ok());
  EXPECT_TRUE(writer.flush().ok());
  EXPECT_EQ(writer.stats().stepsWritten, 6u);
  for (std::uint64_t d = 0; d < 6; ++d) {
    const DumpContents back = readDumpFile(dumpFilePath(tmp.path(), d, 2));
    EXPECT_EQ(back.header, (DumpHeader{d, 2, 3}));
    EXPECT_EQ(back.partials, stepOf(d, 32).partials);
  }
  EXPECT_TRUE(writer.close().ok());
  EXPECT_THAT(writer.submit(stepOf(9, 32)).error, HasSubstr("closed"));
}

TEST(DumpWriter, UnwritableFolderIsReportedNotThrown) {
  TempFolder tmp;
  { std::ofstream(tmp.path() / "blocker") << "x"; }
  std::vector<std::string> logged;
  DumpWriterOptions o;
  o.root = tmp.path() / "blocker" / "dumps";
  o.log = [&](const std::string& line) { logged.push_back(line); };
  DumpWriter writer(o);
  EXPECT_TRUE(writer.submit(stepOf(4, 8)).ok());  // queued; the failure comes later
  const WriteStatus s = writer.flush();
  EXPECT_THAT(s.error, HasSubstr("dump 4 writer 0: not written"));
  EXPECT_THAT(s.error, HasSubstr("blocker"));
  ASSERT_EQ(logged.size(), 1u);
  EXPECT_EQ(logged[0], s.error);
  EXPECT_TRUE(writer.flush().ok());  // reported once
}

TEST(DumpWriter, FullDiskKeepsPublishedFilesValid) {
  TempFolder tmp;
  DumpWriterOptions o;
  o.root = tmp.path();
  o.background = false;
  o.log = [](const std::string&) {};
  DumpWriter writer(o);
  ASSERT_TRUE(writer.submit(stepOf(1, 16)).ok());
  const auto published = dumpFilePath(tmp.path(), 1, 0);

  // Simulate a full disk: files may not grow past 64 KiB.
  rlimit old{};
  getrlimit(RLIMIT_FSIZE, &old);
  const auto previous = std::signal(SIGXFSZ, SIG_IGN);
  rlimit small = old;
  small.rlim_cur = 64 * 1024;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  const WriteStatus big = writer.submit(stepOf(2, 4096));  // about 1 MiB
  const WriteStatus overwrite = writer.submit(stepOf(1, 4096));
  setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, previous);

  EXPECT_THAT(big.error, HasSubstr("dump 2 writer 0: not written"));
  EXPECT_THAT(big.error, HasSubstr("write failed"));
  EXPECT_FALSE(std::filesystem::exists(dumpFilePath(tmp.path(), 2, 0)));
  EXPECT_THAT(overwrite.error, HasSubstr("dump 1 writer 0: not written"));
  // The step published before the disk filled is still there and intact.
  EXPECT_EQ(readDumpFile(published).partials, stepOf(1, 16).partials);
  for (const auto& e : std::filesystem::recursive_directory_iterator(tmp.path()))
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
}

}  // namespace
}  // namespace kiln::formats
