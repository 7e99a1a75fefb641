// SPDX-License-Identifier: Apache-2.0
// Following a running simulation: finish each dump step as soon as all its
// files are published, keep a "latest" image per view, stop on a signal or
// at the run's end marker (formats::writeEndMarker).
#pragma once

#include <atomic>
#include <functional>
#include <string>

#include "kiln/finish/finish_span.h"

namespace kiln::jobs {

struct FollowOptions {
  finish::FinishOptions finish;       // span, views, formats, output; `writeLatest` is implied
  double pollSeconds = 0.5;   // how often the dump root is listed
  const std::atomic<bool>* stop = nullptr;  // set from a signal handler: stop after the current step
  std::function<void(const std::string&)> log;  // one line per finished step
};

// Returns when the end marker is present and every step up to it is done
// (steps still incomplete then are reported as failures), or when *stop is
// set. Dump files are published by rename, so a step is complete once it
// holds as many files as its writer count: no half-written file is read.
finish::FinishSummary followDumps(const FollowOptions& options);

}  // namespace kiln::jobs
