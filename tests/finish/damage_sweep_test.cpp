// SPDX-License-Identifier: Apache-2.0
// Every loss is loud: a byte damaged anywhere in a real dump (file header,
// view, partial and team records, index, trailer), or a file cut at any
// record boundary, makes the finish job fail the items it touches, with a
// message naming the file, the dump and (for a partial) the view; none of a
// failed item's images is written, and every item the damage does not touch
// is finished. Every byte of a dump is under a checksum, so no damage may
// pass.
#include "kiln_test.h"

#include <fstream>
#include <omp.h>
#include <set>

#include <fmt/format.h>

#include "kiln/core/atomic_file.h"
#include "kiln/core/output_names.h"
#include "kiln/finish/finish_span.h"
#include "kiln/formats/dump.h"
#include "kiln/scenes/star_run.h"

namespace kiln::finish {
namespace {

using kiln::testing::TempFolder;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

constexpr std::uint64_t kDump = 7;

std::vector<char> readBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void writeBytes(const fs::path& p, const std::vector<char>& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// One place to damage, and what it belongs to.
struct Damage {
  std::size_t file;       // which of the step's files
  std::size_t offset;     // byte to flip (or, for a cut, the new length)
  std::string what;       // "view record", "partial of view 1", "index", ...
  std::optional<std::uint32_t> view;  // the view a partial belongs to
};

class DamageSweep : public ::testing::Test {
 protected:
  void SetUp() override {
    views = scenes::starViews(16, 16, 12);
    scenes::renderStarStep(pristine, kDump, 16, {{{0, 9, 16}, {0, 16}, {0, 16}}}, views, 1);
    files = formats::listDumpFiles(pristine, kDump);
    ASSERT_EQ(files.size(), 2u);
    for (const fs::path& f : files) bytes.push_back(readBytes(f));
  }

  // Places to damage: every byte of the file header, the record headers and
  // checksums, the index's framing and the trailer, and a dense sample of
  // every payload.
  std::vector<Damage> places() const {
    std::vector<Damage> out;
    for (std::size_t f = 0; f < files.size(); ++f) {
      const formats::DumpReader reader(files[f]);
      for (std::size_t i = 0; i < 48; ++i) out.push_back({f, i, "file header", {}});
      std::uint64_t recordsEnd = 48;
      for (const formats::IndexEntry& e : reader.index()) {
        const std::string what = e.type == formats::RecordType::View ? fmt::format("view record {}", e.viewId)
                                                                     : fmt::format("partial of view {}", e.viewId);
        const std::optional<std::uint32_t> view =
            e.type == formats::RecordType::Partial ? std::optional(e.viewId) : std::nullopt;
        for (std::uint64_t i = 0; i < e.length; ++i) {
          const bool framing = i < 16 || i + 8 >= e.length;
          if (framing || i % std::max<std::uint64_t>(1, e.length / 24) == 0)
            out.push_back({f, static_cast<std::size_t>(e.offset + i), what, view});
        }
        recordsEnd = e.offset + e.length;
      }
      const std::size_t size = bytes[f].size();
      for (std::size_t i = recordsEnd; i + 40 < size; i += std::max<std::size_t>(1, (size - 40 - recordsEnd) / 40))
        out.push_back({f, i, "index", {}});
      for (std::size_t i = size - 40; i < size; ++i) out.push_back({f, i, "trailer", {}});
    }
    return out;
  }

  // The step with one file replaced, finished into a fresh folder.
  FinishSummary finishWith(std::size_t file, const std::vector<char>& content, const fs::path& root,
                           const fs::path& images) const {
    fs::remove_all(root);
    fs::copy(pristine, root, fs::copy_options::recursive);
    writeBytes(formats::dumpStepFolder(root, kDump) / files[file].filename(), content);
    fs::remove_all(images);
    FinishOptions o;
    o.dumpRoot = root;
    o.outputFolder = images;
    o.overwrite = true;
    return finishSpan(o);
  }

  // Which of the step's images are on disk.
  std::set<std::uint32_t> viewsWritten(const fs::path& images) const {
    std::set<std::uint32_t> written;
    for (const View& v : views)
      if (fs::exists(images / (outputStem(v, kDump) + ".png"))) written.insert(v.id);
    return written;
  }

  TempFolder tmp;
  fs::path pristine = tmp.path() / "pristine";
  std::vector<View> views;
  std::vector<fs::path> files;
  std::vector<std::vector<char>> bytes;
};

TEST_F(DamageSweep, NoDamagedByteGoesUnnoticedAndOnlyItsItemsFail) {
  const fs::path root = tmp.path() / "damaged", images = tmp.path() / "images";
  const std::vector<Damage> damages = places();
  ASSERT_GT(damages.size(), 400u);
  for (const Damage& d : damages) {
    std::vector<char> content = bytes[d.file];
    content[d.offset] = static_cast<char>(content[d.offset] ^ 0x5a);
    const FinishSummary s = finishWith(d.file, content, root, images);
    const std::string where = fmt::format("{} byte {} of {}", d.what, d.offset, files[d.file].filename().string());
    ASSERT_FALSE(s.ok()) << where << ": the finish job took the damaged dump";
    const std::set<std::uint32_t> written = viewsWritten(images);
    for (const std::string& failure : s.failures) {
      EXPECT_THAT(failure, HasSubstr(files[d.file].filename().string())) << where;
      EXPECT_THAT(failure, HasSubstr(fmt::format("dump {}", kDump))) << where;
    }
    if (d.view) {
      // A partial's damage fails its view's item alone, and names the view.
      ASSERT_EQ(s.failures.size(), 1u) << where;
      EXPECT_THAT(s.failures[0], HasSubstr(fmt::format("view {} '{}'", *d.view, views[*d.view].name))) << where;
      EXPECT_FALSE(written.count(*d.view)) << where << ": the failed item's image was written";
      EXPECT_EQ(written.size(), views.size() - 1) << where << ": the other views must be finished";
    } else {
      EXPECT_TRUE(written.empty()) << where << ": a step with an unreadable file must write nothing";
    }
  }
}

TEST_F(DamageSweep, AFileCutAtAnyRecordBoundaryFailsTheStepAndNamesIt) {
  const fs::path root = tmp.path() / "cut", images = tmp.path() / "images";
  for (std::size_t f = 0; f < files.size(); ++f) {
    const formats::DumpReader reader(files[f]);
    std::vector<std::size_t> cuts{0, 1, 47, 48};
    for (const formats::IndexEntry& e : reader.index()) cuts.push_back(e.offset), cuts.push_back(e.offset + e.length - 1);
    cuts.push_back(bytes[f].size() - 40);
    cuts.push_back(bytes[f].size() - 1);
    for (std::size_t cut : cuts) {
      std::vector<char> content(bytes[f].begin(), bytes[f].begin() + static_cast<std::ptrdiff_t>(cut));
      const FinishSummary s = finishWith(f, content, root, images);
      const std::string where = fmt::format("{} cut to {} bytes", files[f].filename().string(), cut);
      ASSERT_FALSE(s.ok()) << where;
      for (const std::string& failure : s.failures) {
        EXPECT_THAT(failure, HasSubstr(files[f].filename().string())) << where;
        EXPECT_THAT(failure, HasSubstr(fmt::format("dump {}", kDump))) << where;
      }
      EXPECT_TRUE(viewsWritten(images).empty()) << where;
    }
  }
}

// An item is the unit of atomicity: all its layers (and tiles, windows and
// the sphere it assembles) are published together, or none is.
TEST(ItemAtomicity, ALayeredItemIsWrittenWholeOrNotAtAll) {
  TempFolder tmp;
  const fs::path root = tmp.path() / "dumps", images = tmp.path() / "images";
  const std::vector<View> views = scenes::starViewGallery(16, 16);
  scenes::renderStarStep(root, 0, 16, {{{0, 8, 16}, {0, 16}, {0, 16}}}, views, 1);
  const View& shells = views.at(8);
  ASSERT_GT(layerCount(shells), 4u);
  // Damage the partial of the shell view's layer 5 in one file.
  const fs::path file = formats::listDumpFiles(root, 0).front();
  std::uint64_t at = 0;
  {
    const formats::DumpReader reader(file);
    for (const formats::IndexEntry& e : reader.index())
      if (e.type == formats::RecordType::Partial && e.viewId == shells.id && e.layer == 5) at = e.offset + e.length / 2;
  }
  ASSERT_GT(at, 0u);
  std::vector<char> content = readBytes(file);
  content[at] = static_cast<char>(content[at] ^ 0x5a);
  writeBytes(file, content);
  FinishOptions o;
  o.dumpRoot = root;
  o.outputFolder = images;
  o.tilesRight = 2, o.tilesDown = 1;
  const FinishSummary s = finishSpan(o);
  ASSERT_EQ(s.failures.size(), 1u);
  EXPECT_THAT(s.failures[0], HasSubstr("layer 5"));
  for (std::uint32_t layer = 0; layer < layerCount(shells); ++layer)
    EXPECT_FALSE(fs::exists(images / (outputStem(shells, 0, layer) + ".png"))) << "layer " << layer << " was written";
  EXPECT_TRUE(fs::exists(images / (outputStem(views[0], 0) + ".png"))) << "the other items are finished";
  EXPECT_TRUE(fs::exists(images / (outputStem(views[0], 0) + ".tile1x0.png")));
  // Nothing half-written is left either: no temporary of the failed item.
  for (const auto& e : fs::recursive_directory_iterator(images))
    EXPECT_FALSE(isAtomicTemporary(e.path())) << e.path();
}

// Images are encoded on another thread while the next one composites: an
// encoder's failure there must still fail its item and name the file.
TEST(ItemAtomicity, AnEncoderFailingOnAnotherThreadFailsItsItemByName) {
  TempFolder tmp;
  const fs::path root = tmp.path() / "dumps";
  const std::vector<View> views = scenes::starViewGallery(16, 16);
  scenes::renderStarStep(root, 0, 16, {{{0, 8, 16}, {0, 16}, {0, 16}}}, views, 1);
  const View& shells = views.at(8);
  FinishOptions o;
  o.dumpRoot = root;
  o.views = {shells.name};
  o.outputFolder = tmp.path() / "images";
  // The shell view's images go to images/shells/: a file stands there.
  const fs::path blocked = o.outputFolder / fs::path(outputStem(shells, 0, 0)).parent_path();
  fs::create_directories(o.outputFolder);
  std::ofstream(blocked) << "in the way";
  const int threads = omp_get_max_threads();
  omp_set_num_threads(2);  // the encoder's own thread, whatever this machine has
  const FinishSummary s = finishSpan(o);
  omp_set_num_threads(threads);
  ASSERT_EQ(s.failures.size(), 1u);
  EXPECT_THAT(s.failures[0], HasSubstr(blocked.string()));
  EXPECT_EQ(s.itemsFinished, 0);
  EXPECT_EQ(s.imagesWritten, 0);
}

}  // namespace
}  // namespace kiln::finish
