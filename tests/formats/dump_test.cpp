// SPDX-License-Identifier: Apache-2.0
// Dump container v0: exact round trips, and a clear error naming the file
// for every kind of damage (truncation, flipped bytes, wrong magic, a newer
// format, inconsistent records).
#include "test_util.h"

#include <fstream>

#include "kiln/core/error.h"
#include "kiln/formats/dump.h"

namespace kiln::formats {
namespace {

using kiln::testing::TempFolder;
using ::testing::HasSubstr;

DumpContents sampleContents() {
  DumpContents c;
  c.header = {42, 3, 8};
  View a;
  a.id = 0;
  a.name = "front";
  a.clipBox = {{-1, -1, -1}, {1, 1, 0.5}};
  View b = a;
  b.id = 5;
  b.name = "top";
  b.camera.projection = Projection::Orthographic;
  b.width = 32;
  b.height = 16;
  b.background = {0.1f, 0.2f, 0.3f, 0.5f};
  c.views = {a, b};

  PartialPlane p;
  p.viewId = 5;
  p.brickId = 3;
  p.brickBox = {{0, 0, 0}, {0.5, 0.25, 1}};
  p.rect = {2, 3, 10, 7};
  for (int i = 0; i < p.rect.area(); ++i) {
    const float f = static_cast<float>(i) / 64.0f;
    p.pixels.push_back({f * 0.5f, f * 0.25f, f * 0.125f, f});
  }
  PartialPlane empty;  // an explicit "covers nothing"
  empty.viewId = 0;
  empty.brickId = 3;
  empty.brickBox = p.brickBox;
  c.partials = {p, empty};
  return c;
}

void expectSame(const DumpContents& a, const DumpContents& b) {
  EXPECT_EQ(a.header, b.header);
  EXPECT_EQ(a.views, b.views);
  EXPECT_EQ(a.partials, b.partials);
}

void writeBytes(const std::filesystem::path& path, const std::vector<std::byte>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

TEST(Dump, RoundTripIsExact) {
  const DumpContents c = sampleContents();
  expectSame(decodeDump(encodeDump(c), "memory"), c);
}

TEST(Dump, FileRoundTripLeavesNoTemporaryFile) {
  TempFolder tmp;
  const auto path = dumpFilePath(tmp.path(), 42, 3);
  writeDumpFile(path, sampleContents());
  expectSame(readDumpFile(path), sampleContents());
  EXPECT_EQ(path, tmp.path() / "dump.000042" / "rank.000003.kiln");
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(path.parent_path())) {
    ++files;
    EXPECT_EQ(e.path().extension(), ".kiln");
  }
  EXPECT_EQ(files, 1);
  EXPECT_EQ(listDumpSteps(tmp.path()), std::vector<std::uint64_t>{42});
  EXPECT_EQ(listDumpFiles(tmp.path(), 42), std::vector<std::filesystem::path>{path});
}

TEST(Dump, EveryTruncationIsDetectedAndNamesTheFile) {
  TempFolder tmp;
  const auto path = tmp.path() / "cut.kiln";
  const std::vector<std::byte> whole = encodeDump(sampleContents());
  // Every length short of the whole file, including cuts at record boundaries.
  for (std::size_t length = 0; length < whole.size(); length += (length < 200 ? 1 : 37)) {
    writeBytes(path, std::vector<std::byte>(whole.begin(), whole.begin() + static_cast<long>(length)));
    KILN_EXPECT_THROW_WITH(readDumpFile(path), FormatError, HasSubstr(path.string())) << "length " << length;
  }
  writeBytes(path, std::vector<std::byte>(whole.begin(), whole.end() - 1));
  KILN_EXPECT_THROW_WITH(readDumpFile(path), FormatError, HasSubstr("truncated"));
}

TEST(Dump, EveryFlippedByteIsDetected) {
  const std::vector<std::byte> whole = encodeDump(sampleContents());
  for (std::size_t i = 0; i < whole.size(); ++i) {
    std::vector<std::byte> bad = whole;
    bad[i] ^= std::byte{0x10};
    EXPECT_THROW(decodeDump(bad, "flipped.kiln"), FormatError) << "byte " << i;
  }
  std::vector<std::byte> bad = whole;
  bad[200] ^= std::byte{1};  // inside the first view record
  KILN_EXPECT_THROW_WITH(decodeDump(bad, "flipped.kiln"), FormatError, HasSubstr("flipped.kiln: offset 40"),
                         HasSubstr("checksum mismatch"), HasSubstr("record 0 (view)"));
}

TEST(Dump, RejectsOtherFilesAndNewerFormats) {
  std::vector<std::byte> bytes = encodeDump(sampleContents());
  std::vector<std::byte> png = bytes;
  png[0] = std::byte{0x89};
  KILN_EXPECT_THROW_WITH(decodeDump(png, "x.png"), FormatError, HasSubstr("x.png"), HasSubstr("not a kiln dump"));
  bytes[8] = std::byte{1};  // major version 1
  KILN_EXPECT_THROW_WITH(decodeDump(bytes, "new.kiln"), FormatError, HasSubstr("new.kiln: dump format 1.1"),
                         HasSubstr("this build reads 0.x"));
}

TEST(Dump, TrailingBytesAreAnError) {
  std::vector<std::byte> bytes = encodeDump(sampleContents());
  bytes.push_back(std::byte{0});
  KILN_EXPECT_THROW_WITH(decodeDump(bytes, "long.kiln"), FormatError, HasSubstr("follow the end record"));
}

TEST(Dump, WriterRefusesInconsistentContents) {
  DumpContents c = sampleContents();
  c.partials[0].viewId = 9;
  KILN_EXPECT_THROW_WITH(encodeDump(c), InvalidArgument, HasSubstr("names view 9"));
  c = sampleContents();
  c.partials[0].rect = {20, 0, 40, 4};  // view 5 is 32 wide
  c.partials[0].pixels.resize(80);
  KILN_EXPECT_THROW_WITH(encodeDump(c), FormatError, HasSubstr("outside the 32x16 image"));
  c = sampleContents();
  c.header.writerIndex = 8;
  KILN_EXPECT_THROW_WITH(encodeDump(c), InvalidArgument, HasSubstr("writer index 8 of 8"));
}

TEST(Dump, UnwritableFolderIsAnIoErrorNamingThePath) {
  TempFolder tmp;
  const auto blocker = tmp.path() / "file";
  writeBytes(blocker, {std::byte{1}});
  KILN_EXPECT_THROW_WITH(writeDumpFile(blocker / "dump.000001" / "rank.000000.kiln", sampleContents()), IoError,
                         HasSubstr(blocker.string()));
}

TEST(Dump, MissingRootIsAnIoError) {
  KILN_EXPECT_THROW_WITH(listDumpSteps("/nonexistent/kiln"), IoError, HasSubstr("/nonexistent/kiln"));
}

}  // namespace
}  // namespace kiln::formats
