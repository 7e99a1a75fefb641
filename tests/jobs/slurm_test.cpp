// SPDX-License-Identifier: Apache-2.0
// `kiln jobs slurm`'s script: values of #SBATCH lines that sbatch would
// read as something else are refused by the option's name.
#include "kiln_test.h"

#include "kiln/core/error.h"
#include "kiln/jobs/slurm.h"

namespace kiln::jobs {
namespace {

using ::testing::HasSubstr;

SlurmJob job() {
  SlurmJob j;
  j.kiln = "/opt/kiln/bin/kiln";
  j.finishArguments = {"/data/dumps", "--out", "/data/images"};
  j.partition = "batch";
  j.timeLimit = "01:00:00";
  j.logFolder = "/data/images/logs";
  return j;
}

TEST(SlurmScript, SbatchLinesHoldTheValuesGiven) {
  const std::string script = slurmScript(job());
  EXPECT_THAT(script, HasSubstr("#SBATCH --partition=batch\n"));
  EXPECT_THAT(script, HasSubstr("#SBATCH --time=01:00:00\n"));
  EXPECT_THAT(script, HasSubstr("#SBATCH --output=/data/images/logs/%x.%A_%a.log\n"));
}

// sbatch opens the --output files before the script runs: a `mkdir -p` in
// it would come too late, so the script says the folder must exist first.
TEST(SlurmScript, SaysTheLogFolderMustExistWhenSbatchIsRun) {
  const std::string script = slurmScript(job());
  EXPECT_THAT(script, HasSubstr("# Slurm opens the logs before this script runs: /data/images/logs must exist when "
                                "sbatch is run"));
  EXPECT_LT(script.find("#SBATCH --output="), script.find("# Slurm opens the logs"));
  EXPECT_LT(script.find("# Slurm opens the logs"), script.find("set -euo pipefail"));
}

TEST(SlurmScript, WhitespaceOrPercentInAnSbatchValueIsRefusedByName) {
  const auto refused = [](auto change, const char* message) {
    SlurmJob bad = job();
    change(bad);
    KILN_EXPECT_THROW_WITH(slurmScript(bad), InvalidArgument, HasSubstr(message),
                           HasSubstr("expected no whitespace, control character or '%'"));
  };
  // A newline used to start a line of its own: here, a command of the script.
  refused([](SlurmJob& j) { j.partition = "batch\nrm -rf /data"; }, "--partition \"batch\\nrm -rf /data\"");
  refused([](SlurmJob& j) { j.timeLimit = "1:00 --qos=high"; }, "--time \"1:00 --qos=high\"");
  refused([](SlurmJob& j) { j.logFolder = "/data/100%/logs"; }, "--log-folder \"/data/100%/logs\"");
  refused([](SlurmJob& j) { j.jobName = "kiln\tfinish"; }, "Slurm job name \"kiln\\tfinish\"");
}

}  // namespace
}  // namespace kiln::jobs
