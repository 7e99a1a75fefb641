// SPDX-License-Identifier: Apache-2.0
#include "kiln/jobs/shares.h"

#include <cstdlib>

#include <fmt/format.h>

#include "kiln/core/error.h"

namespace kiln::jobs {
namespace {

std::optional<long> environmentNumber(const char* name) {
  const char* text = std::getenv(name);
  if (!text || !*text) return std::nullopt;
  char* end = nullptr;
  const long value = std::strtol(text, &end, 10);
  if (*end != '\0') throw InvalidArgument(fmt::format("${}='{}': expected a number", name, text));
  return value;
}

}  // namespace

finish::WorkShare shareFromEnvironment(const MpiSession& mpi) {
  unsigned task = 0, tasks = 1;
  if (const std::optional<long> id = environmentNumber("SLURM_ARRAY_TASK_ID")) {
    const long first = environmentNumber("SLURM_ARRAY_TASK_MIN").value_or(0);
    const long step = std::max(1L, environmentNumber("SLURM_ARRAY_TASK_STEP").value_or(1));
    const long count = environmentNumber("SLURM_ARRAY_TASK_COUNT").value_or(1);
    if (count < 1 || *id < first || (*id - first) / step >= count)
      throw InvalidArgument(fmt::format("Slurm array task {} (min {}, step {}, count {}): not a task of the array", *id,
                                        first, step, count));
    task = static_cast<unsigned>((*id - first) / step);
    tasks = static_cast<unsigned>(count);
  }
  const auto ranks = static_cast<unsigned>(mpi.size());
  return {task * ranks + static_cast<unsigned>(mpi.rank()), tasks * ranks};
}

finish::FinishSummary reduceSummary(const finish::FinishSummary& mine, const MpiSession& mpi) {
  if (!mpi.active()) return mine;
  std::vector<long long> counts{mine.items,         mine.itemsFinished, mine.itemsSkipped,
                                mine.itemsFailed,   mine.stepsFinished, mine.imagesWritten,
                                mine.imagesKept,    mine.nonFinitePixels, static_cast<long long>(mine.partials),
                                static_cast<long long>(mine.pixelBytes), static_cast<long long>(mine.storedBytes),
                                static_cast<long long>(mine.seconds * 1e6), static_cast<long long>(mine.partialPixels)};
  mpi.sumToRoot(counts);
  finish::FinishSummary all;
  all.failures = mpi.gatherLinesToRoot(mine.failures);
  if (mpi.rank() != 0) return mine;
  all.items = static_cast<int>(counts[0]), all.itemsFinished = static_cast<int>(counts[1]);
  all.itemsSkipped = static_cast<int>(counts[2]), all.itemsFailed = static_cast<int>(counts[3]);
  all.stepsFinished = static_cast<int>(counts[4]), all.imagesWritten = static_cast<int>(counts[5]);
  all.imagesKept = static_cast<int>(counts[6]), all.nonFinitePixels = counts[7];
  all.partials = static_cast<std::uint64_t>(counts[8]), all.pixelBytes = static_cast<std::uint64_t>(counts[9]);
  all.storedBytes = static_cast<std::uint64_t>(counts[10]), all.partialPixels = static_cast<std::uint64_t>(counts[12]);
  all.seconds = mine.seconds;  // rank 0's wall time; the caller times the whole job
  return all;
}

}  // namespace kiln::jobs
