// SPDX-License-Identifier: Apache-2.0
// Atomic, durable file writes: the one path every kiln writer takes (dumps,
// images, movies, exploration files, markers). A file appears under its
// final name only when complete: it is written to a temporary in the same
// folder, fsync'ed, renamed into place, and the folder is fsync'ed, so after
// a crash or a power loss a reader finds the old file or the new one, never
// a torn one. Writers that go through a library (OpenImageIO, FFmpeg, HDF5)
// let it write temporaryPath() and call commit().
#pragma once

#include <cstddef>
#include <filesystem>
#include <span>

namespace kiln {

class AtomicFile {
 public:
  // Creates missing parent folders. Throws IoError naming the folder.
  explicit AtomicFile(std::filesystem::path path);
  // Not committed: the temporary is removed and the final name untouched.
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  const std::filesystem::path& path() const { return path_; }
  const std::filesystem::path& temporaryPath() const { return temporary_; }

  // Writes the whole temporary (replacing what is there) and leaves it open
  // for nothing: for callers that hold the bytes in memory.
  void write(std::span<const std::byte> bytes);
  // fsync the temporary, rename it over path(), fsync the folder. Throws
  // IoError naming the file; the temporary is then removed. A writer that
  // publishes several files of one folder together may pass false and sync
  // the folder once after the last (syncPath).
  void commit(bool syncFolder = true);
  bool committed() const { return committed_; }

 private:
  std::filesystem::path path_, temporary_;
  bool committed_ = false;
};

// AtomicFile for bytes in memory.
void writeFileAtomically(const std::filesystem::path& path, std::span<const std::byte> bytes);

// Whether a file name is one of AtomicFile's temporaries (".NAME.tmp-PID-N"):
// listings skip them, and a rerun may delete those a crash left behind.
bool isAtomicTemporary(const std::filesystem::path& path);

// fsync of a file or folder by path. Throws IoError naming it.
void syncPath(const std::filesystem::path& path);

}  // namespace kiln
