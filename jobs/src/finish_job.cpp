// SPDX-License-Identifier: Apache-2.0
#include "kiln/jobs/finish_job.h"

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

std::string shellQuoted(const std::string& word) {
  if (!word.empty() && word.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-./:=,+") ==
                           std::string::npos)
    return word;
  std::string out = "'";
  for (char c : word) {
    if (c == '\'') out += "'\\''";
    else out += c;
  }
  out += '\'';
  return out;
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
                                static_cast<long long>(mine.seconds * 1e6)};
  mpi.sumToRoot(counts);
  finish::FinishSummary all;
  all.failures = mpi.gatherLinesToRoot(mine.failures);
  if (mpi.rank() != 0) return mine;
  all.items = static_cast<int>(counts[0]), all.itemsFinished = static_cast<int>(counts[1]);
  all.itemsSkipped = static_cast<int>(counts[2]), all.itemsFailed = static_cast<int>(counts[3]);
  all.stepsFinished = static_cast<int>(counts[4]), all.imagesWritten = static_cast<int>(counts[5]);
  all.imagesKept = static_cast<int>(counts[6]), all.nonFinitePixels = counts[7];
  all.partials = static_cast<std::uint64_t>(counts[8]), all.pixelBytes = static_cast<std::uint64_t>(counts[9]);
  all.storedBytes = static_cast<std::uint64_t>(counts[10]);
  all.seconds = mine.seconds;  // rank 0's wall time; the caller times the whole job
  return all;
}

std::string slurmScript(const SlurmJob& job) {
  if (job.arrayTasks < 1 || job.ranksPerTask < 1 || job.cpusPerRank < 1)
    throw InvalidArgument(fmt::format("Slurm job: {} tasks x {} ranks x {} cpus; expected at least 1 of each",
                                      job.arrayTasks, job.ranksPerTask, job.cpusPerRank));
  if (!job.kiln.is_absolute())
    throw InvalidArgument(fmt::format("Slurm job: kiln binary '{}'; expected an absolute path", job.kiln.string()));
  std::string s = "#!/bin/bash\n";
  s += fmt::format("# Written by `kiln jobs slurm`: {} array tasks x {} ranks, each finishing its share of the span\n",
                   job.arrayTasks, job.ranksPerTask);
  s += "# (kiln splits the (dump, view) items by estimated cost from SLURM_ARRAY_TASK_ID and the MPI rank).\n";
  s += fmt::format("#SBATCH --job-name={}\n", job.jobName);
  s += fmt::format("#SBATCH --array=0-{}\n", job.arrayTasks - 1);
  s += fmt::format("#SBATCH --ntasks={}\n", job.ranksPerTask);
  s += fmt::format("#SBATCH --cpus-per-task={}\n", job.cpusPerRank);
  if (!job.logFolder.empty()) s += fmt::format("#SBATCH --output={}/%x.%A_%a.log\n", job.logFolder.string());
  if (!job.partition.empty()) s += fmt::format("#SBATCH --partition={}\n", job.partition);
  if (!job.timeLimit.empty()) s += fmt::format("#SBATCH --time={}\n", job.timeLimit);
  s += "set -euo pipefail\n";
  s += fmt::format("export OMP_NUM_THREADS={}\n", job.cpusPerRank);
  std::string command = shellQuoted(job.kiln.string()) + " finish";
  for (const std::string& a : job.finishArguments) {
    command += ' ';
    command += shellQuoted(a);
  }
  // kiln exits 1 when some item failed: the task fails, so `sbatch --wait` and afterok see it.
  s += fmt::format("exec {}{}\n", job.ranksPerTask > 1 ? "srun --mpi=pmix " : "", command);
  return s;
}

}  // namespace kiln::jobs
