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
// pair gets its own share. Outside Slurm and MPI: the whole span.
finish::WorkShare shareFromEnvironment(const MpiSession& mpi);

// Sums the counts and gathers the failures of every rank onto rank 0.
finish::FinishSummary reduceSummary(const finish::FinishSummary& mine, const MpiSession& mpi);

}  // namespace kiln::jobs
