// SPDX-License-Identifier: Apache-2.0
// Team sessions (kiln::capi_mpi; libkiln_mpi when installed): the one C
// entry point that needs MPI, so a solver without MPI links none.
#include <mpi.h>

#include "c_session.h"
#include "kiln/formats/dump_writer.h"
#include "kiln/formats/team_writer.h"
#include "kiln/insitu/mpi_ghost_exchange.h"

using namespace kiln;
using kiln::capi::guarded;

extern "C" kiln_status kiln_open_team(kiln_session** session, const char* dump_root, int64_t comm, int32_t team_size,
                                      int32_t threads) {
  return guarded("kiln_open_team", [&] {
    if (!session || !dump_root) throw InvalidArgument("session and dump_root must not be NULL");
    *session = nullptr;
    if (threads < 0) throw InvalidArgument(fmt::format("threads {}; expected >= 0", threads));
    formats::DumpWriterOptions o;
    o.root = dump_root;
    o.encode = formats::chooseCompression();
    const MPI_Comm c = MPI_Comm_f2c(static_cast<MPI_Fint>(comm));
    *session = new kiln_session(std::make_unique<formats::TeamDumpWriter>(c, team_size, std::move(o)), threads,
                                insitu::mpiGhostExchange(c), true);
  });
}
