// SPDX-License-Identifier: Apache-2.0
#include "kiln/jobs/slurm.h"

#include <cctype>

#include <fmt/format.h>

#include "kiln/core/error.h"

namespace kiln::jobs {
namespace {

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

// sbatch ends an #SBATCH option's value at whitespace, a newline would start
// a line (a command, or another #SBATCH), and '%' is a pattern in file
// names: any of them asks Slurm for something other than what was given.
void checkSbatchValue(const char* subject, const std::string& value) {
  for (char c : value)
    if (std::isspace(static_cast<unsigned char>(c)) || std::iscntrl(static_cast<unsigned char>(c)) || c == '%')
      throw InvalidArgument(fmt::format("{} {:?}: expected no whitespace, control character or '%' (it goes into an "
                                        "#SBATCH line)",
                                        subject, value));
}

}  // namespace

std::string slurmScript(const SlurmJob& job) {
  if (job.arrayTasks < 1 || job.ranksPerTask < 1 || job.cpusPerRank < 1)
    throw InvalidArgument(fmt::format("Slurm job: {} tasks x {} ranks x {} cpus; expected at least 1 of each",
                                      job.arrayTasks, job.ranksPerTask, job.cpusPerRank));
  if (!job.kiln.is_absolute())
    throw InvalidArgument(fmt::format("Slurm job: kiln binary '{}'; expected an absolute path", job.kiln.string()));
  checkSbatchValue("Slurm job name", job.jobName);
  checkSbatchValue("--partition", job.partition);
  checkSbatchValue("--time", job.timeLimit);
  checkSbatchValue("--log-folder", job.logFolder.string());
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
  // Slurm opens --output before the script's first line runs: a `mkdir -p`
  // here would be too late, so the script says where the folder must be.
  if (!job.logFolder.empty())
    s += fmt::format("# Slurm opens the logs before this script runs: {} must exist when sbatch is run "
                     "(kiln jobs slurm made it; mkdir -p it where it did not)\n",
                     job.logFolder.string());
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
