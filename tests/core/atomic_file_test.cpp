// SPDX-License-Identifier: Apache-2.0
// The one write path of every kiln output: the final name appears only
// with the whole content, a failed or abandoned write leaves no trace, and
// the temporaries are recognisable so listings skip them.
#include "kiln_test.h"

#include <fstream>
#include <iterator>
#include <span>
#include <string>

#include "kiln/core/atomic_file.h"
#include "kiln/core/error.h"

namespace kiln {
namespace {

using kiln::testing::TempFolder;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

std::string contents(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::span<const std::byte> bytesOf(const std::string& s) { return std::as_bytes(std::span(s.data(), s.size())); }

TEST(AtomicFile, PublishesTheWholeFileUnderItsNameAndCreatesFolders) {
  TempFolder tmp;
  const fs::path path = tmp.path() / "a" / "b" / "out.bin";
  writeFileAtomically(path, bytesOf("first"));
  EXPECT_EQ(contents(path), "first");
  writeFileAtomically(path, bytesOf("second, longer"));
  EXPECT_EQ(contents(path), "second, longer");
  std::size_t entries = 0;
  for (const auto& e : fs::directory_iterator(path.parent_path())) entries += e.is_regular_file();
  EXPECT_EQ(entries, 1u) << "no temporary left behind";
}

TEST(AtomicFile, AnUncommittedFileLeavesTheOldOneAndNoTemporary) {
  TempFolder tmp;
  const fs::path path = tmp.path() / "out.bin";
  writeFileAtomically(path, bytesOf("old"));
  fs::path temporary;
  {
    AtomicFile file(path);
    file.write(bytesOf("new but abandoned"));
    temporary = file.temporaryPath();
    EXPECT_TRUE(fs::exists(temporary));
    EXPECT_TRUE(isAtomicTemporary(temporary));
    EXPECT_EQ(temporary.parent_path(), path.parent_path()) << "the rename must not cross file systems";
  }
  EXPECT_FALSE(fs::exists(temporary));
  EXPECT_EQ(contents(path), "old");
  EXPECT_FALSE(isAtomicTemporary(path));
}

TEST(AtomicFile, ConcurrentWritersGetDistinctTemporaries) {
  TempFolder tmp;
  AtomicFile a(tmp.path() / "x"), b(tmp.path() / "x");
  EXPECT_NE(a.temporaryPath(), b.temporaryPath());
}

TEST(AtomicFile, AnUnwritableFolderIsNamedAndNothingIsLeft) {
  TempFolder tmp;
  const fs::path blocked = tmp.path() / "file-not-folder";
  writeFileAtomically(blocked, bytesOf("x"));
  KILN_EXPECT_THROW_WITH(writeFileAtomically(blocked / "out.bin", bytesOf("y")), IoError, HasSubstr("file-not-folder"));
  EXPECT_EQ(contents(blocked), "x");
}

TEST(AtomicFile, CommitWithoutAWrittenTemporaryFailsAndNamesIt) {
  TempFolder tmp;
  AtomicFile file(tmp.path() / "never.bin");
  KILN_EXPECT_THROW_WITH(file.commit(), IoError, HasSubstr("never.bin"));
  EXPECT_FALSE(fs::exists(tmp.path() / "never.bin"));
}

}  // namespace
}  // namespace kiln
