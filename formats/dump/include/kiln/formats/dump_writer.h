// SPDX-License-Identifier: Apache-2.0
// The solver-side dump writer: dump steps are encoded and written on a
// background thread, so a rank pays only for handing its partials over.
// The queue is bounded: when it is full, submit() waits (nothing is dropped
// and memory does not grow without bound). Nothing here throws into the
// solver: failures come back as WriteStatus and as a log line.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "kiln/formats/dump.h"

namespace kiln::formats {

// Empty message: success.
struct WriteStatus {
  std::string error;
  bool ok() const { return error.empty(); }
};

struct DumpWriterOptions {
  std::filesystem::path root;     // dumps go to ROOT/dump.NNNNNN/rank.RRRRRR.kiln
  std::uint32_t writerIndex = 0;  // this writer (rank or team) ...
  std::uint32_t writerCount = 1;  // ... of how many
  std::size_t queueDepth = 2;     // dump steps that may wait to be written
  bool background = true;         // false: encode and write inside submit()
  // The writer thread's nice value (Linux): it yields the cores to the
  // solver's threads and catches up when they wait. 0 keeps the caller's.
  int threadNice = 10;
  EncodeOptions encode;
  // Where failure lines go; default: stderr, "kiln[writer N]: ...".
  std::function<void(const std::string&)> log;
};

struct DumpWriterStats {
  std::uint64_t stepsWritten = 0;
  std::uint64_t bytesWritten = 0;
  double encodeSeconds = 0;     // on the writer thread
  double writeSeconds = 0;      // on the writer thread
  double submitWaitSeconds = 0; // what the solver waited on a full queue
};

class DumpWriter {
 public:
  explicit DumpWriter(DumpWriterOptions options);
  ~DumpWriter();  // close(); a failure is logged
  DumpWriter(const DumpWriter&) = delete;
  DumpWriter& operator=(const DumpWriter&) = delete;

  // Queues one dump step (its header's writer fields are set from the
  // options). Returns the first failure not yet reported, if any.
  WriteStatus submit(DumpContents contents);
  // Queues a step from records already encoded (an MPI team writer gathers
  // its members' records). Records: views first, then partials.
  WriteStatus submitEncoded(std::uint64_t dumpNumber, std::vector<std::vector<std::byte>> records);
  // Waits until every queued step is on disk.
  WriteStatus flush();
  // flush() and stop the thread; later submits fail.
  WriteStatus close();

  DumpWriterStats stats() const;
  const DumpWriterOptions& options() const { return options_; }

 private:
  struct Job {
    std::uint64_t dumpNumber = 0;
    std::function<std::vector<std::byte>()> encode;
  };
  WriteStatus enqueue(Job job);
  void run(Job& job);
  void loop();
  WriteStatus takeErrorLocked();  // mutex_ held

  DumpWriterOptions options_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<Job> queue_;
  bool busy_ = false;
  bool closed_ = false;
  std::vector<std::string> errors_;  // not yet returned to the caller
  DumpWriterStats stats_;
  std::thread thread_;
};

}  // namespace kiln::formats
