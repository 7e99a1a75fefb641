// SPDX-License-Identifier: Apache-2.0
// The ghost exchange over an MPI communicator (kiln::insitu_mpi, MPI builds).
#pragma once

#include <memory>

#include <mpi.h>

#include "kiln/insitu/ghost_exchange.h"

namespace kiln::insitu {

// Collective over `comm`, which it duplicates (its messages never meet the
// solver's). Every rank of `comm` is a member.
std::unique_ptr<GhostExchange> mpiGhostExchange(MPI_Comm comm);

}  // namespace kiln::insitu
