// SPDX-License-Identifier: Apache-2.0
// kiln jobs plan | slurm: predict finish jobs; write a Slurm job-array script.
#include <cerrno>
#include <filesystem>
#include <limits>
#include <optional>
#include <span>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <unistd.h>

#include "cli_support.h"
#include "kiln/core/atomic_file.h"
#include "kiln/core/error.h"
#include "kiln/core/whole_numbers.h"
#include "kiln/finish/finish_span.h"
#include "kiln/formats/dump_folder.h"
#include "kiln/jobs/job_plan.h"
#include "kiln/jobs/slurm.h"

namespace {

using namespace kiln;
namespace fs = std::filesystem;

// The `kiln` front end the tasks run: beside this program (the build tree,
// bin/), or bin/ above the install's libexec/kiln.
fs::path frontEnd() {
  const fs::path self = fs::canonical("/proc/self/exe");
  for (const fs::path& candidate : {self.parent_path() / "kiln", self.parent_path().parent_path().parent_path() / "bin" / "kiln"}) {
    std::error_code ec;
    if (fs::is_regular_file(candidate, ec)) return candidate;
  }
  throw IoError(fmt::format("{}: cannot find the kiln program beside it", self.string()));
}

jobs::PlannedView parsePlannedView(const std::string& v) {
  const std::vector<std::string_view> counted = splitFields(v, '*');
  const std::vector<std::string_view> sizes = splitFields(counted.front(), 'x');
  const auto field = [&](const std::vector<std::string_view>& fields, std::size_t i, int otherwise) {
    return i < fields.size() ? wholeInt(fields[i], 1) : std::optional<int>(otherwise);
  };
  const std::optional<int> width = field(sizes, 0, 0), height = field(sizes, 1, 0), layers = field(sizes, 2, 1),
                           count = field(counted, 1, 1);
  if (counted.size() > 2 || sizes.size() < 2 || sizes.size() > 3 || !width || !height || !layers || !count)
    throw InvalidArgument(fmt::format("--view '{}': expected WxH[xLAYERS][*COUNT], whole numbers from 1 to {}", v,
                                      std::numeric_limits<int>::max()));
  jobs::PlannedView pv;
  pv.width = *width, pv.height = *height, pv.layers = *layers, pv.count = *count;
  return pv;
}

// What every finish task would refuse, refused once now rather than in each
// of thousands of tasks: the image formats, by the finish's own check, and
// views that the span's first step already written lacks (steps yet to come,
// or damaged, are left to the tasks to check and report).
void checkFinishFlags(const fs::path& root, const std::string& dumps, const std::string& formats,
                      const std::string& views) {
  finish::FinishOptions asked;
  asked.extensions = cli::splitList(formats);  // as kiln finish reads them
  asked.views = cli::splitList(views);
  finish::checkFinishOptions(asked);
  const finish::DumpSpan span = finish::parseDumpSpan(dumps);
  std::error_code ec;
  if (asked.views.empty() || !fs::is_directory(root, ec)) return;
  for (std::uint64_t dump : formats::listDumpSteps(root)) {
    if (!span.contains(dump)) continue;
    std::optional<finish::OpenStep> step;
    try {
      step.emplace(dump, formats::listDumpFiles(root, dump));
    } catch (const Error&) {
      return;
    }
    try {
      finish::checkViewsNamed(*step, asked.views);
    } catch (const Error& e) {
      throw InvalidArgument(fmt::format("--views '{}': {}", views, e.what()));
    }
    return;
  }
}

// sbatch opens each task's --output file before the script runs, so a
// `mkdir -p` in the script would come too late: a missing folder fails every
// task with no log at all. The folder is made here, whether the script is
// written or printed (to be piped into sbatch), and made first, so a folder
// that cannot be made leaves no script behind.
void makeLogFolder(const fs::path& folder) {
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (!ec && ::access(folder.c_str(), W_OK) != 0) ec.assign(errno, std::generic_category());
  if (ec)
    throw IoError(fmt::format("log folder {}: cannot be made or written ({}); expected a folder the array tasks can "
                              "write their logs in (--log-folder)",
                              folder.string(), ec.message()));
}

// --paper is a preset: --ranks and --teams given with it win, as --view and
// --finish-ranks do. Returns what replaced the paper's, for the plan to say:
// the paper's figures printed after it are then of another run.
std::string applyPaperShape(jobs::RunShape& shape, bool ranksGiven, bool teamsGiven) {
  jobs::RunShape paper = jobs::srendPaperShape();
  std::string given;
  if (ranksGiven) given += fmt::format(" --ranks {} (not {})", shape.ranks, paper.ranks), paper.ranks = shape.ranks;
  if (teamsGiven) given += fmt::format(" --teams {} (not {})", shape.teams, paper.teams), paper.teams = shape.teams;
  shape = paper;
  return given;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Plan finish jobs, write Slurm scripts", "kiln jobs"};
  app.require_subcommand(1);
  jobs::SlurmJob slurm;
  std::string dumps, views, formats = "png", root, out, scriptPath;
  std::vector<std::string> extra;
  auto* slurmCmd = app.add_subcommand("slurm", "Write an sbatch script: a job array finishing a span in shares");
  slurmCmd->add_option("DUMPDIR", root, "Dump folder")->required();
  slurmCmd->add_option("--out", out, "Image folder")->required();
  slurmCmd->add_option("--dumps", dumps, "Dump numbers A:B[:STEP]");
  slurmCmd->add_option("--views", views, "Views, comma-separated");
  slurmCmd->add_option("--format", formats, "Image formats")->capture_default_str();
  slurmCmd->add_option("--tasks", slurm.arrayTasks, "Array tasks")->capture_default_str();
  slurmCmd->add_option("--ranks", slurm.ranksPerTask, "MPI ranks per task (srun --mpi=pmix)")->capture_default_str();
  slurmCmd->add_option("--cpus", slurm.cpusPerRank, "Cores per rank (OpenMP threads)")->capture_default_str();
  slurmCmd->add_option("--partition", slurm.partition, "Slurm partition");
  slurmCmd->add_option("--time", slurm.timeLimit, "Time limit, e.g. 01:00:00");
  slurmCmd->add_option("--log-folder", slurm.logFolder, "Where each task writes its log");
  slurmCmd->add_option("--script", scriptPath, "Write the script here (default: print it)");
  slurmCmd->add_option("--finish-args", extra, "More arguments for kiln finish (e.g. --tiles 4x2)");
  jobs::RunShape shape;
  bool paper = false;
  std::vector<std::string> planViews;
  std::string precision = "f16", finishRanks;
  bool measure = false;
  auto* planCmd = app.add_subcommand("plan", "Predict dump bytes, files, finish memory and time from measured rates");
  planCmd->add_flag("--paper", paper,
                    "The Srend paper's 110,592-rank, 216-team PPMstar run; --ranks, --teams, --view and "
                    "--finish-ranks given with it replace the paper's");
  const CLI::Option* ranksFlag =
      planCmd->add_option("--ranks", shape.ranks, "Solver ranks (bricks)")->capture_default_str();
  const CLI::Option* teamsFlag =
      planCmd->add_option("--teams", shape.teams, "Team writers (dump files per step)")->capture_default_str();
  planCmd->add_option("--view", planViews, "WxH[xLAYERS][*COUNT], repeatable (default 1024x512)");
  planCmd->add_option("--precision", precision, "Partial precision: u8, u16, f16, f32")->capture_default_str();
  planCmd->add_option("--finish-ranks", finishRanks, "Finish rank counts to predict, comma-separated");
  planCmd->add_flag("--measure", measure, "Measure this machine's rates again (they are kept in ~/.cache/kiln)");
  if (const std::optional<int> status = cli::parseCommandLine(app, argc, argv)) return *status;

  return cli::runCommand("jobs", [&] {
    if (slurmCmd->parsed()) {
      slurm.kiln = frontEnd();
      slurm.finishArguments = {fs::absolute(root).string(), "--out", fs::absolute(out).string(), "--format", formats, "-q"};
      checkFinishFlags(root, dumps, formats, views);
      if (!dumps.empty()) slurm.finishArguments.insert(slurm.finishArguments.end(), {"--dumps", dumps});
      if (!views.empty()) slurm.finishArguments.insert(slurm.finishArguments.end(), {"--views", views});
      slurm.finishArguments.insert(slurm.finishArguments.end(), extra.begin(), extra.end());
      if (slurm.logFolder.empty()) slurm.logFolder = fs::absolute(out) / "logs";
      const std::string script = jobs::slurmScript(slurm);
      makeLogFolder(slurm.logFolder);
      if (scriptPath.empty()) {
        fmt::print("{}", script);
      } else {
        writeFileAtomically(scriptPath, std::as_bytes(std::span(script.data(), script.size())));
        fmt::print("wrote {}: sbatch {} ({} array tasks x {} ranks; logs in {})\n", scriptPath, scriptPath,
                   slurm.arrayTasks, slurm.ranksPerTask, slurm.logFolder.string());
      }
      return 0;
    }
    const std::string paperReplaced = paper ? applyPaperShape(shape, ranksFlag->count() > 0, teamsFlag->count() > 0) : "";
    if (!paperReplaced.empty()) fmt::print("--paper: the paper's run with{}, as given\n", paperReplaced);
    if (!planViews.empty()) shape.views.clear();
    for (const std::string& v : planViews) shape.views.push_back(parsePlannedView(v));
    if (shape.views.empty()) shape.views.push_back({});
    shape.precision = cli::parsePrecision(precision);
    if (!finishRanks.empty()) shape.finishRanks = cli::parsePositiveList(finishRanks, "--finish-ranks");
    jobs::checkRunShape(shape);  // before any rates are measured
    std::string note;
    const jobs::MeasuredRates rates = jobs::cachedRates(shape.precision, measure, &note);
    fmt::print("{}", jobs::formatPlan(shape, rates, jobs::planRun(shape, rates)));
    fmt::print("({})\n", note);
    if (paper)
      fmt::print("paper (section 7{}): 36 GB per dump from 216 teams; 8 GB of incoming buffers + 2.2 GB target for 16 "
                 "shells at 4096x2048 RGBA; about 7 minutes on one thread per dump; 82 images\n",
                 paperReplaced.empty() ? "" : ", its 110,592 ranks in 216 teams");
    return 0;
  });
}
