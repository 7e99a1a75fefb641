// SPDX-License-Identifier: Apache-2.0
#include "kiln/jobs/follow.h"

#include <chrono>
#include <set>
#include <thread>

#include <fmt/format.h>

#include "kiln/core/error.h"
#include "kiln/formats/dump_folder.h"
#include "kiln/formats/dump_reader.h"

namespace kiln::jobs {
using namespace kiln::finish;
namespace {

// How many files the step holds and how many its writers said it would.
std::pair<std::size_t, std::size_t> stepFill(const std::filesystem::path& root, std::uint64_t dump) {
  const std::vector<std::filesystem::path> files = formats::listDumpFiles(root, dump);
  if (files.empty()) return {0, 1};
  for (const std::filesystem::path& f : files) {
    try {
      return {files.size(), formats::DumpReader(f).header().writerCount};
    } catch (const Error&) {
      // A published file that cannot be read will not heal: let finish report it.
    }
  }
  return {files.size(), files.size()};
}

}  // namespace

FinishSummary followDumps(const FollowOptions& options) {
  const auto say = [&](const std::string& line) {
    if (options.log) options.log(line);
  };
  const auto stopped = [&] { return options.stop && options.stop->load(); };
  const std::filesystem::path& root = options.finish.dumpRoot;
  FinishSummary total;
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
    if (std::filesystem::is_directory(root, ec)) steps = formats::listDumpSteps(root);
    for (std::uint64_t dump : steps) {
      if (stopped()) break;
      if (done.count(dump) || !options.finish.dumps.contains(dump)) continue;
      const auto [present, expected] = stepFill(root, dump);
      if (present < expected) continue;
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
          const auto [present, expected] = stepFill(root, dump);
          total.failures.push_back(fmt::format("dump {}: incomplete when the run ended ({} of {} files in {})", dump,
                                               present, expected, formats::dumpStepFolder(root, dump).string()));
          total.itemsFailed++;
        }
      say(fmt::format("the run ended at dump {}: stopping", *end));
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
