// SPDX-License-Identifier: Apache-2.0
// The solver-side dump writer: steps are encoded and written on a
// background thread, so a rank pays only for handing its partials over. The
// queue is bounded: when it is full, submit() waits (nothing is dropped and
// memory does not grow without bound). Failures come back as WriteStatus
// and as a log line.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "kiln/formats/dump_sink.h"

namespace kiln::formats {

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

class DumpWriter final : public DumpSink {
 public:
  explicit DumpWriter(DumpWriterOptions options);
  ~DumpWriter() override;  // close(); a failure is logged
  DumpWriter(const DumpWriter&) = delete;
  DumpWriter& operator=(const DumpWriter&) = delete;

  // Queues one step (its header's writer fields are set from the options).
  WriteStatus submit(DumpContents step) override;
  WriteStatus submitFailure(std::uint64_t dumpNumber, std::string reason) override;
  // Queues a step from records already encoded (a team writer gathers its
  // members' records). Records: views first, then partials, then any team record.
  WriteStatus submitEncoded(std::uint64_t dumpNumber, std::vector<std::vector<std::byte>> records);
  WriteStatus flush() override;
  WriteStatus close() override;

  DumpWriterStats stats() const;
  const DumpWriterOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kiln::formats
