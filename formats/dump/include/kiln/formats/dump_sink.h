// SPDX-License-Identifier: Apache-2.0
// Where a solver's finished dump steps go: one file per process
// (DumpWriter), or an MPI team's shared file (TeamDumpWriter). The in-situ
// session talks to this interface only. Nothing here throws into the
// solver: failures come back as WriteStatus.
#pragma once

#include <string>

#include "kiln/formats/dump_file.h"

namespace kiln::formats {

// Empty message: success.
struct WriteStatus {
  std::string error;
  bool ok() const { return error.empty(); }
};

class DumpSink {
 public:
  virtual ~DumpSink() = default;
  // Hands one step over (this writer's partials and the views they use).
  // Returns the first failure not yet reported. For teams: collective.
  virtual WriteStatus submit(DumpContents step) = 0;
  // Hands over a step this member could not make (a failed render, a call
  // out of order): a team still takes part in the step's collectives and
  // records the member as missing with `reason`; a file writer writes
  // nothing and returns the reason.
  virtual WriteStatus submitFailure(std::uint64_t dumpNumber, std::string reason) = 0;
  // Waits until every queued step is on disk.
  virtual WriteStatus flush() = 0;
  // flush() and stop; later submits fail.
  virtual WriteStatus close() = 0;
};

}  // namespace kiln::formats
