// SPDX-License-Identifier: Apache-2.0
// Dump container v1: round trips at every precision (exact at f32, within
// half a quantization step otherwise), transparent tiles skipped, seeking by
// view through the index, and a clear error naming the file for every kind
// of damage (truncation, flipped bytes, wrong magic, a newer format).
#include "kiln_test.h"

#include <cstdlib>
#include <cstring>
#include <cmath>
#include <fstream>
#include <limits>

#include <fmt/format.h>

#include "kiln/core/error.h"
#include "kiln/formats/dump.h"
#include "record_framing.h"

namespace kiln::formats {
namespace {

using kiln::testing::TempFolder;
using ::testing::AllOf;
using ::testing::HasSubstr;

PartialPlane rampPartial(std::uint32_t viewId, std::uint32_t brickId, PixelRect rect) {
  PartialPlane p;
  p.viewId = viewId;
  p.brickId = brickId;
  p.layer = 2;
  p.brickBox = {{0, 0, 0}, {0.5, 0.25, 1}};
  p.rect = rect;
  // Transparent on the left, a ramp on the right: some tiles are skipped.
  for (int y = rect.y0; y < rect.y1; ++y)
    for (int x = rect.x0; x < rect.x1; ++x) {
      const float f = x < 18 ? 0.0f : static_cast<float>(x + y) / 64.0f;
      p.pixels.push_back({f * 0.5f, f * 0.25f, f * 0.125f, f});
    }
  return p;
}

DumpContents sampleContents(PixelPrecision precision = PixelPrecision::F32) {
  DumpContents c;
  c.header = {42, 3, 8};
  View a;
  a.id = 0;
  a.name = "front";
  a.clipBox = {{-1, -1, -1}, {1, 1, 0.5}};
  a.precision = precision;
  View b = a;
  b.id = 5;
  b.name = "top";
  b.camera.projection = Projection::Orthographic;
  b.width = 32;
  b.height = 16;
  b.background = {0.1f, 0.2f, 0.3f, 0.5f};
  b.shellRadii = {0.5, 1, 2, 3};  // three layers: the ramp partial is layer 2
  c.views = {a, b};
  PartialPlane empty;  // an explicit "covers nothing"
  empty.viewId = 0;
  empty.brickId = 3;
  empty.brickBox = {{0, 0, 0}, {0.5, 0.25, 1}};
  c.partials = {rampPartial(5, 3, {2, 3, 30, 16}), empty};
  return c;
}

void writeBytes(const std::filesystem::path& path, const std::vector<std::byte>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

TEST(Dump, RoundTripIsExactAtF32) {
  for (PixelCompression compression : {PixelCompression::None, PixelCompression::Zstd, PixelCompression::Lz4}) {
    const DumpContents c = sampleContents();
    const DumpContents back = decodeDump(encodeDump(c, {compression, 3, 16}), "memory");
    EXPECT_EQ(back.header, c.header);
    EXPECT_EQ(back.views, c.views);
    EXPECT_EQ(back.partials, c.partials);
  }
}

TEST(Dump, RoundTripIsWithinHalfAStepAtEveryPrecision) {
  // Half a step: of 1/255 and 1/65535 for the integer precisions; of the
  // value's own spacing for f16 (2^(e - 10) for v in [2^e, 2^(e+1)), so half
  // of it is 2^(e - 11); below 2^-14 the subnormal spacing 2^-24).
  const struct {
    PixelPrecision precision;
    float absolute;
    bool floating;
  } cases[] = {{PixelPrecision::U8, 0.5f / 255, false}, {PixelPrecision::U16, 0.5f / 65535, false},
               {PixelPrecision::F16, 0x1p-25f, true}};
  for (const auto& k : cases) {
    DumpContents c = sampleContents(k.precision);
    // Values no precision holds exactly, from 1 down to 1e-6.
    for (std::size_t i = 0; i < c.partials[0].pixels.size(); ++i) {
      const float a = std::pow(10.0f, -6.0f * static_cast<float>(std::abs(std::sin(0.37 * static_cast<double>(i)))));
      c.partials[0].pixels[i] = {a * 0.7310586f, a * 0.3f, a * 0.1234567f, a};
    }
    const std::vector<std::byte> bytes = encodeDump(c);
    const DumpContents back = decodeDump(bytes, "memory");
    ASSERT_EQ(back.partials.size(), 2u);
    const PartialPlane &p = c.partials[0], &q = back.partials[0];
    ASSERT_EQ(q.rect, p.rect);
    const auto halfStep = [&](float v) {
      if (!k.floating || std::abs(v) < 0x1p-14f) return k.absolute * 1.0001f;
      return std::ldexp(1.0f, std::ilogb(v) - 11) * 1.0001f;
    };
    for (std::size_t i = 0; i < p.pixels.size(); ++i) {
      EXPECT_NEAR(q.pixels[i].r, p.pixels[i].r, halfStep(p.pixels[i].r)) << toString(k.precision);
      EXPECT_NEAR(q.pixels[i].a, p.pixels[i].a, halfStep(p.pixels[i].a)) << toString(k.precision);
    }
    // Lossless at the stored precision: decoding and re-encoding gives the same bytes.
    EXPECT_EQ(encodeDump(back), bytes) << toString(k.precision);
  }
}

TEST(Dump, NonFinitePixelsAreStoredAsZeroAtEveryPrecision) {
  for (PixelPrecision precision : {PixelPrecision::U8, PixelPrecision::U16, PixelPrecision::F16, PixelPrecision::F32}) {
    DumpContents c = sampleContents(precision);
    auto& px = c.partials[0].pixels;
    px[20] = {std::numeric_limits<float>::quiet_NaN(), 0.5f, 0.25f, 0.5f};
    px[21] = {std::numeric_limits<float>::infinity(), 0.5f, 0.25f, 0.5f};
    px[22] = {-std::numeric_limits<float>::infinity(), 0.5f, 0.25f, 0.5f};
    const DumpContents back = decodeDump(encodeDump(c), "memory");
    for (int i : {20, 21, 22}) {
      EXPECT_EQ(back.partials[0].pixels[static_cast<std::size_t>(i)].r, 0.0f) << toString(precision) << " pixel " << i;
      EXPECT_NEAR(back.partials[0].pixels[static_cast<std::size_t>(i)].a, 0.5f, 2.5e-3f);
    }
  }
}

TEST(Dump, TransparentTilesAreNotStoredAndCompressionShrinksData) {
  // LZ4 unless asked otherwise: the default is what every solver writes.
  for (const EncodeOptions& options : {EncodeOptions{PixelCompression::Zstd, 3, 8}, EncodeOptions{.tileSize = 8}}) {
    const DumpContents c = sampleContents(PixelPrecision::U8);
    const std::vector<std::byte> bytes = encodeDump(c, options);
    const DumpReader reader(bytes, "memory");
    const IndexEntry& entry = reader.index()[2];  // views 0, 5, then the ramp partial
    ASSERT_EQ(entry.type, RecordType::Partial);
    const PartialStorage s = reader.storageOf(entry);
    EXPECT_EQ(s.tilesTotal, 4u * 2u);  // 28x13 pixels in 8x8 tiles
    EXPECT_EQ(s.tilesStored, 4u);      // x < 18 is transparent: 2 of 4 tile columns
    EXPECT_EQ(s.compression, options.compression == PixelCompression::Zstd ? PixelCompression::Zstd : PixelCompression::Lz4);
    EXPECT_LT(s.storedBytes, 28u * 13u * 4u / 2u);
  }
}

TEST(Dump, CompressionIsChosenByNameAndBadNamesAreRefused) {
  EXPECT_EQ(withCompression({}, "lz4").compression, PixelCompression::Lz4);
  EXPECT_EQ(withCompression({}, "none").compression, PixelCompression::None);
  const EncodeOptions zstd = withCompression({}, "zstd");
  EXPECT_EQ(zstd.compression, PixelCompression::Zstd);
  EXPECT_EQ(zstd.zstdLevel, 1);
  EXPECT_EQ(withCompression({}, "zstd:-3").zstdLevel, -3);
  EXPECT_EQ(compressionName(withCompression({}, "zstd:19")), "zstd:19");
  EXPECT_EQ(compressionName(EncodeOptions{}), "lz4");
  for (const char* bad : {"", "LZ4", "zstd:", "zstd:0", "zstd:20", "zstd:-8", "zstd:3x", "zstd3", "gzip"})
    KILN_EXPECT_THROW_WITH((void)withCompression({}, bad), InvalidArgument,
                           HasSubstr(fmt::format("dump compression '{}': expected lz4, zstd", bad)));
}

TEST(Dump, CompressionFromTheEnvironmentIsNamedWhenWrong) {
  ::setenv("KILN_DUMP_COMPRESSION", "zstd:5", 1);
  EXPECT_EQ(compressionName(chooseCompression()), "zstd:5");
  EXPECT_EQ(compressionName(chooseCompression("none")), "none");  // a command's flag wins
  ::setenv("KILN_DUMP_COMPRESSION", "fast", 1);
  KILN_EXPECT_THROW_WITH((void)chooseCompression(), InvalidArgument,
                         HasSubstr("KILN_DUMP_COMPRESSION: dump compression 'fast'"));
  ::unsetenv("KILN_DUMP_COMPRESSION");
  EXPECT_EQ(compressionName(chooseCompression()), "lz4");
}

TEST(Dump, TheReaderSaysWhichFormatVersionWroteTheFile) {
  std::vector<std::byte> bytes = encodeDump(sampleContents(), {PixelCompression::Zstd, 1, 16});
  EXPECT_EQ(DumpReader(bytes, "memory").formatMinor(), kDumpFormatMinor);
  // A file as kiln 1.4 wrote it (its minor version, the header rehashed) reads, and says so.
  bytes[10] = std::byte{4}, bytes[11] = std::byte{0};
  const std::uint64_t hash = detail::hashOf(bytes.data(), 40);
  std::memcpy(bytes.data() + 40, &hash, 8);
  const DumpReader older(bytes, "older.kiln");
  EXPECT_EQ(older.formatMinor(), 4);
  EXPECT_EQ(older.readAll().partials, sampleContents().partials);
}

TEST(Dump, IndexSeeksToOneView) {
  DumpContents c = sampleContents();
  c.partials.push_back(rampPartial(5, 4, {0, 0, 32, 16}));
  const std::vector<std::byte> bytes = encodeDump(c);
  const DumpReader reader(bytes, "memory");
  EXPECT_EQ(reader.views().size(), 2u);
  const std::vector<PartialPlane> top = reader.readPartials(5);
  ASSERT_EQ(top.size(), 2u);
  EXPECT_EQ(top[0], c.partials[0]);
  EXPECT_EQ(top[1], c.partials[2]);
  EXPECT_TRUE(reader.readPartials(0)[0].empty());
}

TEST(Dump, FileRoundTripLeavesNoTemporaryFile) {
  TempFolder tmp;
  const auto path = dumpFilePath(tmp.path(), 42, 3);
  writeDumpFile(path, sampleContents());
  EXPECT_EQ(readDumpFile(path).partials, sampleContents().partials);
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
  for (std::size_t length = 0; length < whole.size(); length += (length < 200 ? 1 : 13)) {
    writeBytes(path, std::vector<std::byte>(whole.begin(), whole.begin() + static_cast<long>(length)));
    KILN_EXPECT_THROW_WITH(readDumpFile(path), FormatError, HasSubstr(path.string())) << "length " << length;
  }
  writeBytes(path, std::vector<std::byte>(whole.begin(), whole.end() - 1));
  KILN_EXPECT_THROW_WITH(readDumpFile(path), FormatError, HasSubstr("truncated"));
}

TEST(Dump, EveryFlippedByteIsDetected) {
  const std::vector<std::byte> whole = encodeDump(sampleContents(PixelPrecision::U16));
  for (std::size_t i = 0; i < whole.size(); ++i) {
    std::vector<std::byte> bad = whole;
    bad[i] ^= std::byte{0x10};
    KILN_EXPECT_THROW_WITH(decodeDump(bad, "flipped.kiln"), FormatError, HasSubstr("flipped.kiln: ")) << "byte " << i;
  }
  std::vector<std::byte> bad = whole;
  bad[200] ^= std::byte{1};  // inside the first view record
  KILN_EXPECT_THROW_WITH(decodeDump(bad, "flipped.kiln"), FormatError, HasSubstr("flipped.kiln: offset 48"),
                         HasSubstr("checksum mismatch"), HasSubstr("view 0"));
}

TEST(Dump, RejectsOtherFilesAndNewerFormats) {
  std::vector<std::byte> bytes = encodeDump(sampleContents());
  std::vector<std::byte> png = bytes;
  png[0] = std::byte{0x89};
  KILN_EXPECT_THROW_WITH(decodeDump(png, "x.png"), FormatError, HasSubstr("x.png"), HasSubstr("not a kiln dump"));
  bytes[8] = std::byte{2};  // major version 2
  KILN_EXPECT_THROW_WITH(decodeDump(bytes, "new.kiln"), FormatError, HasSubstr("new.kiln: dump format 2."),
                         HasSubstr("this build reads 1.x"), HasSubstr("upgrade kiln"));
}

TEST(Dump, TrailingBytesAreAnError) {
  std::vector<std::byte> bytes = encodeDump(sampleContents());
  bytes.push_back(std::byte{0});
  KILN_EXPECT_THROW_WITH(decodeDump(bytes, "long.kiln"), FormatError, HasSubstr("long.kiln"), HasSubstr("trailer"));
}

// A writer of one rank whose step lost two views names both: one entry per
// member and view, so more entries than members (such a step used to be
// refused whole, "not written", its other views' partials with it).
TEST(Dump, ATeamRecordNamesEveryLostViewOfAMember) {
  DumpContents c = sampleContents();
  c.team = TeamStatus{1, {{0, 0u, "view 0 refused"}, {0, 5u, "view 5 refused"}}};
  const DumpContents back = decodeDump(encodeDump(c), "memory");
  ASSERT_TRUE(back.team);
  EXPECT_EQ(*back.team, *c.team);
  EXPECT_EQ(back.partials, c.partials);
  c.team->missing[1].member = 1;
  KILN_EXPECT_THROW_WITH(encodeDump(c), InvalidArgument, HasSubstr("missing member 1 of a team of 1"));
}

// A box with a NaN would make the visibility order (and so the image)
// arbitrary: the reader refuses the partial, naming it.
TEST(Dump, APartialWithANanBrickBoxIsRefused) {
  DumpContents c = sampleContents();
  c.partials[0].brickBox.lo.x = std::nan("");
  const std::vector<std::byte> bytes = encodeDump(c);
  const DumpReader reader(bytes, "memory");
  int checked = 0;
  for (const IndexEntry& e : reader.index())
    if (e.type == RecordType::Partial && e.brickId == 3 && e.viewId == 5) {
      KILN_EXPECT_THROW_WITH(reader.footprintOf(e), FormatError, HasSubstr("brick box"), HasSubstr("no NaN"));
      ++checked;
    }
  EXPECT_EQ(checked, 1);
}

TEST(Dump, WriterRefusesInconsistentContents) {
  DumpContents c = sampleContents();
  c.partials[0].viewId = 9;
  KILN_EXPECT_THROW_WITH(encodeDump(c), InvalidArgument, HasSubstr("names view 9"));
  c = sampleContents();
  c.partials[0].layer = 3;  // the view has three
  KILN_EXPECT_THROW_WITH(encodeDump(c), InvalidArgument, HasSubstr("layer 3; the view has 3 layers"));
  c = sampleContents();
  c.partials[0].rect = {20, 0, 40, 4};  // view 5 is 32 wide
  c.partials[0].pixels.resize(80);
  KILN_EXPECT_THROW_WITH(encodeDump(c), InvalidArgument, HasSubstr("outside the 32x16 image"));
  c = sampleContents();
  c.header.writerIndex = 8;
  KILN_EXPECT_THROW_WITH(encodeDump(c), InvalidArgument, HasSubstr("writer index 8 of 8"));
  c = sampleContents();
  c.views.push_back(c.views[0]);
  KILN_EXPECT_THROW_WITH(encodeDump(c), InvalidArgument, HasSubstr("view 0 appears twice"));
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

// `kiln dump verify dumps/` takes a folder for every dump file in it; a
// folder handed to the reader itself is named as one (not "cannot map").
TEST(Dump, AFolderStandsForItsDumpFilesAndIsNoDumpFile) {
  TempFolder tmp;
  const auto a = dumpFilePath(tmp.path(), 7, 1), b = dumpFilePath(tmp.path(), 3, 0), c = dumpFilePath(tmp.path(), 7, 0);
  for (const auto& path : {a, b, c}) writeDumpFile(path, sampleContents());
  writeBytes(tmp.path() / "dump.000007" / ".rank.000002.kiln.tmp-1-2", {std::byte{1}});  // a writer's temporary
  writeBytes(tmp.path() / "notes.txt", {std::byte{1}});
  EXPECT_EQ(dumpFilesUnder(tmp.path()), (std::vector<std::filesystem::path>{b, c, a}));
  EXPECT_EQ(dumpFilesUnder(a.parent_path()), (std::vector<std::filesystem::path>{c, a}));
  KILN_EXPECT_THROW_WITH(DumpReader(a.parent_path()), IoError,
                         AllOf(HasSubstr(a.parent_path().string()), HasSubstr("not a dump file: a folder")));
  KILN_EXPECT_THROW_WITH(dumpFilesUnder(tmp.path() / "missing"), IoError, HasSubstr("missing"));
}

}  // namespace
}  // namespace kiln::formats
