// SPDX-License-Identifier: Apache-2.0
#include "kiln/jobs/shares.h"

#include <cstdint>
#include <cstdlib>
#include <limits>
#include <optional>

#include <fmt/format.h>

#include "kiln/core/error.h"
#include "kiln/core/whole_numbers.h"

namespace kiln::jobs {
namespace {

constexpr std::int64_t kMostShares = std::numeric_limits<unsigned>::max();  // WorkShare counts in unsigned

// The Slurm variable `name` (`what` for errors) as a whole number in
// [low, high]; unset or empty: nothing. Slurm writes plain decimals, so
// anything else is a broken job.
std::optional<std::int64_t> environmentNumber(const char* name, const char* what, std::int64_t low,
                                              std::int64_t high) {
  const char* text = std::getenv(name);
  if (!text || !*text) return std::nullopt;
  if (const std::optional<std::int64_t> value = wholeInteger(text, low, high)) return value;
  throw InvalidArgument(
      fmt::format("${}='{}': expected {}, a whole number from {} to {}", name, text, what, low, high));
}

}  // namespace

finish::WorkShare shareFromEnvironment(const MpiSession& mpi) {
  constexpr std::int64_t most = std::numeric_limits<std::int64_t>::max();
  const auto ranks = static_cast<std::int64_t>(mpi.size());
  std::int64_t task = 0, tasks = 1;
  if (const std::optional<std::int64_t> id = environmentNumber("SLURM_ARRAY_TASK_ID", "a task id", 0, most)) {
    const std::int64_t first = environmentNumber("SLURM_ARRAY_TASK_MIN", "a task id", 0, most).value_or(0);
    const std::int64_t step = environmentNumber("SLURM_ARRAY_TASK_STEP", "a step", 1, most).value_or(1);
    // Every (task, rank) pair gets a share, so tasks x ranks must fit a share count.
    tasks = environmentNumber("SLURM_ARRAY_TASK_COUNT", "a task count", 1, kMostShares / ranks).value_or(1);
    if (*id < first || (*id - first) % step != 0 || (*id - first) / step >= tasks)
      throw InvalidArgument(fmt::format("$SLURM_ARRAY_TASK_ID={} (min {}, step {}, count {}): not a task of the array; "
                                        "expected MIN + k * STEP with 0 <= k < COUNT",
                                        *id, first, step, tasks));
    task = (*id - first) / step;
  }
  return {static_cast<unsigned>(task * ranks + mpi.rank()), static_cast<unsigned>(tasks * ranks)};
}

finish::WorkShare shareOfShare(finish::WorkShare part, finish::WorkShare whole) {
  const std::int64_t count = std::int64_t{part.count} * whole.count;
  if (count > kMostShares)
    throw InvalidArgument(fmt::format("--share {}/{}: split again into the {} shares of Slurm and MPI, {} shares; "
                                      "expected at most {}",
                                      part.index, part.count, whole.count, count, kMostShares));
  return {part.index * whole.count + whole.index, static_cast<unsigned>(count)};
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
