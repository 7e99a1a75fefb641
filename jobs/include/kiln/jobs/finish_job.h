// SPDX-License-Identifier: Apache-2.0
// Finish jobs at scale: which share of a span this process does (MPI rank,
// Slurm array task, or both), the summary gathered to one rank, and the
// sbatch script `kiln jobs slurm` writes.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "kiln/finish/finish_span.h"
#include "kiln/jobs/mpi_session.h"

namespace kiln::jobs {

// Slurm array task (SLURM_ARRAY_TASK_ID relative to _MIN, in steps of _STEP,
// of SLURM_ARRAY_TASK_COUNT) times MPI rank of size: every (task, rank)
// pair gets its own share. Outside Slurm and MPI: the whole span.
finish::WorkShare shareFromEnvironment(const MpiSession& mpi);

// Sums the counts and gathers the failures of every rank onto rank 0.
finish::FinishSummary reduceSummary(const finish::FinishSummary& mine, const MpiSession& mpi);

struct SlurmJob {
  std::filesystem::path kiln;             // the kiln binary the tasks run (absolute)
  std::vector<std::string> finishArguments;  // after `kiln finish`
  int arrayTasks = 1;
  int ranksPerTask = 1;                   // > 1: srun --mpi=pmix, MPI inside each task
  int cpusPerRank = 1;
  std::string jobName = "kiln-finish";
  std::string partition;                  // empty: the cluster's default
  std::string timeLimit;                  // e.g. "01:00:00"; empty: the partition's
  std::filesystem::path logFolder;        // one log per task: NAME.JOBID_TASK.log
};

// A ready sbatch script; arguments are shell-quoted.
std::string slurmScript(const SlurmJob& job);

}  // namespace kiln::jobs
