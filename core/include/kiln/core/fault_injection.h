// SPDX-License-Identifier: Apache-2.0
// Test hooks for failure paths that cannot be provoked from outside: one
// team member's encode failing, one MPI rank's finish item running out of
// memory. KILN_FAULT="SITE@RANK[,SITE@RANK...]" (RANK * for every rank)
// makes the named site fail on that rank. Unset, every check is one
// comparison with a cached empty list.
#pragma once

#include <string_view>

namespace kiln {

bool faultRequested(std::string_view site, int rank);

}  // namespace kiln
