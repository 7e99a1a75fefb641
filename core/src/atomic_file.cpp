// SPDX-License-Identifier: Apache-2.0
#include "kiln/core/atomic_file.h"

#include <atomic>
#include <cerrno>
#include <cstring>
#include <string>

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include "kiln/core/error.h"

namespace kiln {
namespace fs = std::filesystem;
namespace {

[[noreturn]] void failIo(const fs::path& path, std::string_view what, int err) {
  throw IoError(fmt::format("{}: {}: {}", path.string(), what, std::strerror(err)));
}

// Unique per process and call, so threads and processes never share one.
fs::path temporaryFor(const fs::path& path) {
  static std::atomic<unsigned> counter{0};
  return path.parent_path() / fmt::format(".{}.tmp-{}-{}", path.filename().string(), ::getpid(), counter++);
}

void syncDescriptor(int fd, const fs::path& path) {
  while (::fsync(fd) != 0) {
    if (errno == EINTR) continue;
    // Folders on some file systems refuse fsync; the rename is still atomic.
    if (errno == EINVAL || errno == EROFS) return;
    failIo(path, "fsync failed", errno);
  }
}

}  // namespace

void syncPath(const fs::path& path) {
  const int fd = ::open(path.empty() ? "." : path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) failIo(path, "cannot open for fsync", errno);
  try {
    syncDescriptor(fd, path);
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
}

AtomicFile::AtomicFile(fs::path path) : path_(std::move(path)), temporary_(temporaryFor(path_)) {
  if (path_.filename().empty()) throw IoError(fmt::format("{}: expected a file name, not a folder", path_.string()));
  if (path_.has_parent_path()) {
    std::error_code ec;
    fs::create_directories(path_.parent_path(), ec);
    if (ec) failIo(path_.parent_path(), "cannot create folder", ec.value());
  }
}

AtomicFile::~AtomicFile() {
  if (!committed_) ::unlink(temporary_.c_str());
}

void AtomicFile::write(std::span<const std::byte> bytes) {
  const int fd = ::open(temporary_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) failIo(temporary_, "cannot open for writing", errno);
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      failIo(temporary_, "write failed", err);
    }
    done += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0) failIo(temporary_, "close failed", errno);
}

void AtomicFile::commit(bool syncFolder) {
  if (committed_) return;
  // The data reaches the disk before the name does: a crash after the
  // rename cannot leave a complete-looking name over torn contents.
  const int fd = ::open(temporary_.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) failIo(temporary_, "cannot open the temporary file (was it written?)", errno);
  try {
    syncDescriptor(fd, temporary_);
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
  if (::rename(temporary_.c_str(), path_.c_str()) != 0) failIo(path_, "cannot rename the temporary file into place", errno);
  committed_ = true;
  // The rename itself is durable once the folder is.
  if (syncFolder) syncPath(path_.has_parent_path() ? path_.parent_path() : fs::path("."));
}

void writeFileAtomically(const fs::path& path, std::span<const std::byte> bytes) {
  AtomicFile file(path);
  file.write(bytes);
  file.commit();
}

bool isAtomicTemporary(const fs::path& path) {
  const std::string name = path.filename().string();
  return name.size() > 1 && name.front() == '.' && name.find(".tmp-") != std::string::npos;
}

}  // namespace kiln
