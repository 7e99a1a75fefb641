// SPDX-License-Identifier: Apache-2.0
// Team sessions (kiln::capi_mpi; libkiln_mpi when installed): the one C
// entry point that needs MPI, so a solver without MPI links none.
#include <mpi.h>

#include <limits>
#include <string>

#include "c_session.h"
#include "kiln/formats/dump_writer.h"
#include "kiln/formats/team_writer.h"
#include "kiln/insitu/mpi_ghost_exchange.h"

using namespace kiln;
using kiln::capi::guarded;

namespace {

// What is wrong with this rank's own arguments, or "".
std::string ownProblem(int64_t comm, int32_t teamSize, int32_t threads) {
  if (comm < std::numeric_limits<MPI_Fint>::min() || comm > std::numeric_limits<MPI_Fint>::max())
    return fmt::format("comm {} is no MPI communicator handle (expected a Fortran handle, MPI_Comm_c2f)", comm);
  if (teamSize < 1) return fmt::format("team size {}; expected >= 1 ranks per dump file", teamSize);
  if (threads < 0) return fmt::format("threads {}; expected >= 0", threads);
  return {};
}

}  // namespace

extern "C" kiln_status kiln_open_team(kiln_session** session, const char* dump_root, int64_t comm, int32_t team_size,
                                      int32_t threads) {
  return guarded("kiln_open_team", [&] {
    if (session) *session = nullptr;
    int initialized = 0, finalized = 0;
    MPI_Initialized(&initialized);
    MPI_Finalized(&finalized);
    if (!initialized || finalized)
      throw InvalidArgument("MPI is not initialized (or already finalized); expected a call between MPI_Init and "
                            "MPI_Finalize");
    std::string problem = ownProblem(comm, team_size, threads);
    if (problem.rfind("comm ", 0) == 0) throw InvalidArgument(problem);  // no communicator to agree over
    if (problem.empty() && (!session || !dump_root)) problem = "session and dump_root must not be NULL";
    // The ranks agree before any of them refuses: a refusal on one rank
    // alone would leave the others waiting in the team's collectives.
    const MPI_Comm c = MPI_Comm_f2c(static_cast<MPI_Fint>(comm));
    const int mine = problem.empty() ? 0 : 1;
    int any = 0;
    MPI_Allreduce(&mine, &any, 1, MPI_INT, MPI_MAX, c);
    if (any && problem.empty()) problem = "another rank of the communicator was refused its arguments; every rank refuses";
    if (!problem.empty()) throw InvalidArgument(problem);
    formats::DumpWriterOptions o;
    o.root = dump_root;
    o.encode = formats::chooseCompression();
    *session = new kiln_session(std::make_unique<formats::TeamDumpWriter>(c, team_size, std::move(o)), threads,
                                insitu::mpiGhostExchange(c), true);
  });
}
