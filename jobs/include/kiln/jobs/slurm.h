// SPDX-License-Identifier: Apache-2.0
// `kiln jobs slurm`: the sbatch script of a job array whose tasks each finish
// their share of a span (shares.h splits the work from the task id).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace kiln::jobs {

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

// A ready sbatch script; arguments are shell-quoted. Throws InvalidArgument,
// naming the `kiln jobs slurm` option, for a value of an #SBATCH line
// (partition, time, log folder, job name) holding whitespace, a control
// character or '%'. The script does not make the log folder: sbatch opens
// the logs before it runs (its caller makes it; the script says so).
std::string slurmScript(const SlurmJob& job);

}  // namespace kiln::jobs
