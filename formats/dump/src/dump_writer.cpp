// SPDX-License-Identifier: Apache-2.0
#include "kiln/formats/dump_writer.h"

#include <cstdio>

#include <sys/resource.h>
#include <unistd.h>

#include <fmt/format.h>

#include "kiln/core/error.h"

namespace kiln::formats {
namespace fs = std::filesystem;
namespace {

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

DumpWriter::DumpWriter(DumpWriterOptions options) : options_(std::move(options)) {
  if (!options_.log)
    options_.log = [index = options_.writerIndex](const std::string& line) {
      std::fprintf(stderr, "kiln[writer %u]: %s\n", index, line.c_str());
    };
  if (options_.queueDepth == 0) options_.queueDepth = 1;
  if (options_.background) thread_ = std::thread([this] { loop(); });
}

DumpWriter::~DumpWriter() { close(); }

WriteStatus DumpWriter::submit(DumpContents contents) {
  contents.header.writerIndex = options_.writerIndex;
  contents.header.writerCount = options_.writerCount;
  const std::uint64_t dump = contents.header.dumpNumber;
  const EncodeOptions encode = options_.encode;
  return enqueue({dump, [c = std::move(contents), encode] { return encodeDump(c, encode); }});
}

WriteStatus DumpWriter::submitEncoded(std::uint64_t dumpNumber, std::vector<std::vector<std::byte>> records) {
  const DumpHeader header{dumpNumber, options_.writerIndex, options_.writerCount};
  return enqueue({dumpNumber, [header, r = std::move(records)] { return assembleDump(header, r); }});
}

WriteStatus DumpWriter::enqueue(Job job) {
  {
    std::unique_lock lock(mutex_);
    if (closed_) {
      return {fmt::format("dump {} writer {}: the writer is closed; nothing was written", job.dumpNumber,
                          options_.writerIndex)};
    }
    if (options_.background) {
      const auto start = std::chrono::steady_clock::now();
      changed_.wait(lock, [&] { return queue_.size() < options_.queueDepth; });
      stats_.submitWaitSeconds += secondsSince(start);
      queue_.push_back(std::move(job));
      changed_.notify_all();
      return takeErrorLocked();
    }
  }
  run(job);
  std::lock_guard lock(mutex_);
  return takeErrorLocked();
}

void DumpWriter::run(Job& job) {
  const fs::path path = dumpFilePath(options_.root, job.dumpNumber, options_.writerIndex);
  std::string failure;
  std::uint64_t bytes = 0;
  double encodeSeconds = 0, writeSeconds = 0;
  try {
    auto start = std::chrono::steady_clock::now();
    const std::vector<std::byte> file = job.encode();
    encodeSeconds = secondsSince(start);
    start = std::chrono::steady_clock::now();
    writeFileAtomically(path, file);
    writeSeconds = secondsSince(start);
    bytes = file.size();
  } catch (const std::exception& e) {
    failure = fmt::format("dump {} writer {}: not written: {}", job.dumpNumber, options_.writerIndex, e.what());
  }
  if (!failure.empty()) options_.log(failure);
  std::lock_guard lock(mutex_);
  if (failure.empty()) {
    stats_.stepsWritten++;
    stats_.bytesWritten += bytes;
    stats_.encodeSeconds += encodeSeconds;
    stats_.writeSeconds += writeSeconds;
  } else {
    errors_.push_back(std::move(failure));
  }
}

void DumpWriter::loop() {
#ifdef __linux__
  // Per-thread nice: setpriority on this thread's id affects only it.
  if (options_.threadNice != 0) setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), options_.threadNice);
#endif
  for (;;) {
    Job job;
    {
      std::unique_lock lock(mutex_);
      changed_.wait(lock, [&] { return !queue_.empty() || closed_; });
      if (queue_.empty()) return;  // closed and drained
      job = std::move(queue_.front());
      queue_.pop_front();
      busy_ = true;
      changed_.notify_all();
    }
    run(job);
    std::lock_guard lock(mutex_);
    busy_ = false;
    changed_.notify_all();
  }
}

WriteStatus DumpWriter::flush() {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return queue_.empty() && !busy_; });
  return takeErrorLocked();
}

WriteStatus DumpWriter::close() {
  {
    std::lock_guard lock(mutex_);
    if (closed_ && !thread_.joinable()) return takeErrorLocked();
    closed_ = true;
    changed_.notify_all();
  }
  if (thread_.joinable()) thread_.join();
  std::lock_guard lock(mutex_);
  return takeErrorLocked();
}

DumpWriterStats DumpWriter::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

WriteStatus DumpWriter::takeErrorLocked() {
  if (errors_.empty()) return {};
  WriteStatus s{errors_.front()};
  if (errors_.size() > 1) s.error += fmt::format(" (and {} more failed steps)", errors_.size() - 1);
  errors_.clear();
  return s;
}

}  // namespace kiln::formats
