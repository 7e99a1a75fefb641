// SPDX-License-Identifier: Apache-2.0
// The finish job (Srend's finish_dump): a span of dump steps and a list of
// views become finished images. Plans the items (work_plan.h), does this
// job's share of them, partials streaming one at a time into each target.
#pragma once

#include "kiln/finish/finish_options.h"
#include "kiln/finish/step_check.h"
#include "kiln/finish/work_plan.h"

namespace kiln::finish {

// Never throws for bad dumps or a failed item: the item is reported in
// `failures` (file, dump, view, what), writes none of its images, and the
// other items go on. Throws InvalidArgument for bad options and IoError when
// the dump root cannot be listed.
FinishSummary finishSpan(const FinishOptions& options);

// Throws InvalidArgument for options no finish can act on (an unknown image
// format, a PNG depth, tiles, bands...): finishSpan's first check, and what
// `kiln jobs slurm` checks before a job array would meet it in every task.
void checkFinishOptions(const FinishOptions& options);

}  // namespace kiln::finish
