// SPDX-License-Identifier: Apache-2.0
// Finish jobs at scale: which share of a span this process does (MPI rank,
// Slurm array task, or both), and the summary gathered to one rank.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "kiln/finish/finish_span.h"
#include "kiln/jobs/mpi_session.h"

namespace kiln::jobs {

// Slurm array task (SLURM_ARRAY_TASK_ID relative to _MIN, in steps of _STEP,
// of SLURM_ARRAY_TASK_COUNT) times MPI rank of size: every (task, rank)
// pair gets its own share. Outside Slurm and MPI: the whole span. Throws
// InvalidArgument naming the variable for a value Slurm would not set, or an
// id that is not a task of the array.
finish::WorkShare shareFromEnvironment(const MpiSession& mpi);

// Share `part` (kiln finish --share I/N) split again into the shares of
// `whole` (shareFromEnvironment). Throws InvalidArgument, naming --share,
// when the shares would not fit a share count.
finish::WorkShare shareOfShare(finish::WorkShare part, finish::WorkShare whole);

// Sums the counts and gathers the failures of every rank onto rank 0.
finish::FinishSummary reduceSummary(const finish::FinishSummary& mine, const MpiSession& mpi);

}  // namespace kiln::jobs
