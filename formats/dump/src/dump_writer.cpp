// SPDX-License-Identifier: Apache-2.0
#include "kiln/formats/dump_writer.h"

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <exception>
#include <mutex>
#include <new>
#include <thread>

#include <sys/resource.h>
#include <unistd.h>

#include <fmt/format.h>

#include "kiln/core/atomic_file.h"
#include "kiln/core/error.h"
#include "kiln/formats/dump_folder.h"

namespace kiln::formats {
namespace {

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

struct DumpWriter::Impl {
  struct Job {
    std::uint64_t dumpNumber = 0;
    std::function<std::vector<std::byte>()> encode;
  };

  explicit Impl(DumpWriterOptions o) : options(std::move(o)) {
    if (!options.log)
      options.log = [index = options.writerIndex](const std::string& line) {
        std::fprintf(stderr, "kiln[writer %u]: %s\n", index, line.c_str());
      };
    if (options.queueDepth == 0) options.queueDepth = 1;
    if (options.background) thread = std::thread([this] { loop(); });
  }

  WriteStatus enqueue(Job job) {
    {
      std::unique_lock lock(mutex);
      if (closed)
        return {fmt::format("dump {} writer {}: the writer is closed; nothing was written", job.dumpNumber,
                            options.writerIndex)};
      if (options.background) {
        const auto start = std::chrono::steady_clock::now();
        changed.wait(lock, [&] { return queue.size() < options.queueDepth; });
        stats.submitWaitSeconds += secondsSince(start);
        queue.push_back(std::move(job));
        changed.notify_all();
        return takeErrorLocked();
      }
    }
    run(job);
    std::lock_guard lock(mutex);
    return takeErrorLocked();
  }

  // Never throws: it runs on the writer thread, where an exception would end
  // the solver (std::terminate). A failure that cannot even be described
  // (out of memory while formatting it) is still counted and reported.
  void run(Job& job) noexcept {
    bool failed = false;
    std::string failure;
    std::uint64_t bytes = 0;
    double encodeSeconds = 0, writeSeconds = 0;
    try {
      const std::filesystem::path path = dumpFilePath(options.root, job.dumpNumber, options.writerIndex);
      auto start = std::chrono::steady_clock::now();
      const std::vector<std::byte> file = job.encode();
      encodeSeconds = secondsSince(start);
      start = std::chrono::steady_clock::now();
      writeFileAtomically(path, file);
      writeSeconds = secondsSince(start);
      bytes = file.size();
    } catch (...) {
      failed = true;
      failure = describeFailure(job.dumpNumber, std::current_exception());
    }
    if (!failure.empty()) {
      try {
        options.log(failure);
      } catch (...) {
        // The status below still carries it.
      }
    }
    std::lock_guard lock(mutex);
    if (!failed) {
      stats.stepsWritten++;
      stats.bytesWritten += bytes;
      stats.encodeSeconds += encodeSeconds;
      stats.writeSeconds += writeSeconds;
      return;
    }
    try {
      if (failure.empty()) throw std::bad_alloc();
      errors.push_back(std::move(failure));
    } catch (...) {
      undescribedFailures++;
    }
  }

  // "dump N writer W: not written: why", or "" when even that cannot be made.
  std::string describeFailure(std::uint64_t dump, std::exception_ptr thrown) const noexcept {
    try {
      try {
        std::rethrow_exception(thrown);
      } catch (const std::bad_alloc&) {
        return fmt::format("dump {} writer {}: not written: out of memory", dump, options.writerIndex);
      } catch (const std::exception& e) {
        return fmt::format("dump {} writer {}: not written: {}", dump, options.writerIndex, e.what());
      } catch (...) {
        return fmt::format("dump {} writer {}: not written: internal error (unknown exception)", dump,
                           options.writerIndex);
      }
    } catch (...) {
      return {};
    }
  }

  void loop() {
#ifdef __linux__
    // Per-thread nice: setpriority on this thread's id affects only it.
    if (options.threadNice != 0) setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), options.threadNice);
#endif
    for (;;) {
      Job job;
      {
        std::unique_lock lock(mutex);
        changed.wait(lock, [&] { return !queue.empty() || closed; });
        if (queue.empty()) return;  // closed and drained
        job = std::move(queue.front());
        queue.pop_front();
        busy = true;
        changed.notify_all();
      }
      run(job);
      std::lock_guard lock(mutex);
      busy = false;
      changed.notify_all();
    }
  }

  WriteStatus flush() {
    std::unique_lock lock(mutex);
    changed.wait(lock, [&] { return queue.empty() && !busy; });
    return takeErrorLocked();
  }

  WriteStatus close() {
    {
      std::lock_guard lock(mutex);
      if (closed && !thread.joinable()) return takeErrorLocked();
      closed = true;
      changed.notify_all();
    }
    if (thread.joinable()) thread.join();
    std::lock_guard lock(mutex);
    return takeErrorLocked();
  }

  WriteStatus takeErrorLocked() {
    if (errors.empty() && undescribedFailures == 0) return {};
    WriteStatus s{errors.empty() ? fmt::format("writer {}: {} steps not written (out of memory while reporting why)",
                                               options.writerIndex, undescribedFailures)
                                 : errors.front()};
    if (errors.size() > 1) s.error += fmt::format(" (and {} more failed steps)", errors.size() - 1);
    if (!errors.empty() && undescribedFailures > 0)
      s.error += fmt::format(" (and {} more not described: out of memory)", undescribedFailures);
    errors.clear();
    undescribedFailures = 0;
    return s;
  }

  DumpWriterOptions options;
  mutable std::mutex mutex;
  std::condition_variable changed;
  std::deque<Job> queue;
  bool busy = false;
  bool closed = false;
  std::vector<std::string> errors;  // not yet returned to the caller
  std::size_t undescribedFailures = 0;  // failed steps whose reason could not be kept
  DumpWriterStats stats;
  std::thread thread;
};

DumpWriter::DumpWriter(DumpWriterOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}

DumpWriter::~DumpWriter() {
  const WriteStatus s = impl_->close();
  if (!s.ok()) impl_->options.log(s.error);
}

WriteStatus DumpWriter::submit(DumpContents step) {
  step.header.writerIndex = impl_->options.writerIndex;
  step.header.writerCount = impl_->options.writerCount;
  const std::uint64_t dump = step.header.dumpNumber;
  const EncodeOptions encode = impl_->options.encode;
  return impl_->enqueue({dump, [c = std::move(step), encode] { return encodeDump(c, encode); }});
}

WriteStatus DumpWriter::submitFailure(std::uint64_t dumpNumber, std::string reason) {
  // The step's file says why it holds nothing, so the finish job names the
  // reason instead of a bare missing file.
  DumpContents failed;
  failed.header.dumpNumber = dumpNumber;
  failed.team = TeamStatus{1, {{0, std::nullopt, std::move(reason)}}};
  return submit(std::move(failed));
}

WriteStatus DumpWriter::submitEncoded(std::uint64_t dumpNumber, std::vector<std::vector<std::byte>> records) {
  const DumpHeader header{dumpNumber, impl_->options.writerIndex, impl_->options.writerCount};
  return impl_->enqueue({dumpNumber, [header, r = std::move(records)] { return assembleDump(header, r); }});
}

WriteStatus DumpWriter::flush() { return impl_->flush(); }
WriteStatus DumpWriter::close() { return impl_->close(); }

DumpWriterStats DumpWriter::stats() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->stats;
}

const DumpWriterOptions& DumpWriter::options() const { return impl_->options; }

}  // namespace kiln::formats
