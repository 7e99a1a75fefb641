// SPDX-License-Identifier: Apache-2.0
#include "kiln/jobs/follow.h"

#include <algorithm>
#include <chrono>
#include <optional>
#include <set>
#include <thread>

#include <fmt/format.h>

#include "kiln/core/error.h"
#include "kiln/formats/dump_folder.h"
#include "kiln/formats/dump_reader.h"

namespace kiln::jobs {
using namespace kiln::finish;
namespace {

// How many files a step holds and how many its writers said it would
// (unknown while it holds none).
struct StepFill {
  std::size_t present = 0;
  std::optional<std::size_t> expected;
  bool complete() const { return expected && present >= *expected; }
  std::string describe() const {
    return expected ? fmt::format("{} of {} files", present, *expected) : std::string("no files yet");
  }
};

StepFill stepFill(const std::filesystem::path& root, std::uint64_t dump) {
  const std::vector<std::filesystem::path> files = formats::listDumpFiles(root, dump);
  if (files.empty()) return {};
  for (const std::filesystem::path& f : files) {
    try {
      return {files.size(), formats::DumpReader(f).header().writerCount};
    } catch (const Error&) {
      // A published file that cannot be read will not heal: let finish report it.
    }
  }
  return {files.size(), files.size()};
}

// A span with a last dump ends there: following it stops once every dump of
// it is done, end marker or not.
// `done` holds only dumps of the span, so counting them is enough.
bool spanDone(const DumpSpan& span, const std::set<std::uint64_t>& done) {
  const std::uint64_t first = span.first.value_or(0);
  if (!span.last || *span.last < first) return false;
  return done.size() >= (*span.last - first) / std::max<std::uint64_t>(span.step, 1) + 1;
}

}  // namespace

FinishSummary followDumps(const FollowOptions& options) {
  const auto say = [&](const std::string& line) {
    if (options.log) options.log(line);
  };
  const auto stopped = [&] { return options.stop && options.stop->load(); };
  // Options no step could be finished with fail now, not at the first step
  // a run publishes minutes later.
  checkFinishOptions(options.finish);
  if (!(options.pollSeconds > 0 && options.pollSeconds <= 3600))
    throw InvalidArgument(fmt::format("--poll {}: expected seconds between looks, > 0 and at most 3600",
                                      options.pollSeconds));
  const std::filesystem::path& root = options.finish.dumpRoot;
  FinishSummary total;
  bool toldWaiting = false;
  std::set<std::uint64_t> done;
  std::optional<std::uint64_t> newest;
  const auto started = std::chrono::steady_clock::now();
  while (!stopped()) {
    // Read the marker before listing: steps it covers are all published by then.
    std::optional<std::uint64_t> end;
    try {
      end = formats::readEndMarker(root);
    } catch (const Error& e) {
      total.failures.push_back(e.what());
      break;
    }
    std::vector<std::uint64_t> steps;
    std::error_code ec;
    if (std::filesystem::is_directory(root, ec)) {
      steps = formats::listDumpSteps(root);
    } else if (!toldWaiting) {  // the run may not have made it yet; say so once
      say(fmt::format("{} is not there yet: waiting for the run to make it", root.string()));
      toldWaiting = true;
    }
    for (std::uint64_t dump : steps) {
      if (stopped()) break;
      if (done.count(dump) || !options.finish.dumps.contains(dump)) continue;
      if (!stepFill(root, dump).complete()) continue;
      FinishOptions f = options.finish;
      f.dumps = DumpSpan{dump, dump, 1};
      f.writeLatest = !newest || dump > *newest;
      const FinishSummary s = finishSpan(f);
      total.add(s);
      done.insert(dump);
      if (s.ok()) newest = std::max(newest.value_or(dump), dump);
      say(fmt::format("dump {:06}: {} images written{}{}", dump, s.imagesWritten, f.writeLatest ? ", latest updated" : "",
                      s.ok() ? "" : " (FAILED: " + s.failures.front() + ")"));
    }
    if (end) {
      for (std::uint64_t dump : steps)
        if (dump <= *end && !done.count(dump) && options.finish.dumps.contains(dump)) {
          total.failures.push_back(fmt::format("dump {}: incomplete when the run ended ({} in {})", dump,
                                               stepFill(root, dump).describe(),
                                               formats::dumpStepFolder(root, dump).string()));
          total.itemsFailed++;
        }
      say(fmt::format("the run ended at dump {}: stopping", *end));
      break;
    }
    if (spanDone(options.finish.dumps, done)) {
      say(fmt::format("every dump of the span up to {} is done: stopping", *options.finish.dumps.last));
      break;
    }
    const auto wake = std::chrono::steady_clock::now() + std::chrono::duration<double>(options.pollSeconds);
    while (!stopped() && std::chrono::steady_clock::now() < wake)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  total.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return total;
}

}  // namespace kiln::jobs
