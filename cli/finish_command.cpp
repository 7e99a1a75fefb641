// SPDX-License-Identifier: Apache-2.0
// kiln finish DUMPDIR --out DIR [--dumps A:B[:STEP]] [--views ...] [--movie OUT ...] [--follow]
// One process, an MPI rank of many, or a Slurm array task: each does its
// share of the (dump, view) items; rank 0 prints the job's summary.
#include <atomic>
#include <chrono>
#include <csignal>
#include <map>
#include <memory>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli_support.h"
#include "kiln/core/error.h"
#include "kiln/finish/finish_span.h"
#include "kiln/formats/dump_folder.h"
#include "kiln/jobs/follow.h"
#include "kiln/jobs/mpi_session.h"
#include "kiln/jobs/progress.h"
#include "kiln/jobs/shares.h"
#if KILN_HAVE_FFMPEG
#include "movie_flags.h"
#endif

namespace {

using namespace kiln;

std::atomic<bool> stopRequested{false};
extern "C" void requestStop(int) { stopRequested = true; }

struct FinishFlags {
  std::string formats = "png", dumps, span, views, tiles, share;
  bool follow = false, noSphere = false, layersOpaque = false, quiet = false;
  double pollSeconds = 0.5;
};

int report(const finish::FinishSummary& s, const std::filesystem::path& folder, double seconds) {
  // The rate in float bytes (16 per pixel, what is composited), the unit
  // of the paper's finish figures and of bench/bench_finish_files.py.
  const double floatMiB = static_cast<double>(s.partialPixels) * 16 / (1 << 20);
  fmt::print("finished {} of {} (dump, view) items in {:.2f} s: {} images written, {} skipped (up to date), {} failed; "
             "{} partials, {:.2f} M partial pixels ({:.1f} MiB as floats, {:.1f} MiB/s){}\n",
             s.itemsFinished + s.itemsSkipped, s.items, seconds, s.imagesWritten, s.imagesKept, s.itemsFailed,
             s.partials, static_cast<double>(s.partialPixels) / 1e6, floatMiB, seconds > 0 ? floatMiB / seconds : 0.0,
             folder.empty() ? "" : ", in " + folder.string());
  if (s.nonFinitePixels > 0) fmt::print("warning: {} non-finite pixels replaced\n", s.nonFinitePixels);
  if (!s.ok() && s.items == 0) {  // nothing to finish: not a failed item
    for (const std::string& f : s.failures) fmt::print(stderr, "kiln finish: {}\n", f);
    return 1;
  }
  if (!s.ok()) {
    fmt::print(stderr, "kiln finish: {} items failed (no image of a failed item was written; the others were):\n",
               s.failures.size());
    for (const std::string& f : s.failures) fmt::print(stderr, "  {}\n", f);
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Composite the dumps of a span of dump steps into images", "kiln finish"};
  cli::keepFreedImagesInTheHeap();
  finish::FinishOptions finish;
  FinishFlags flags;
  app.add_option("DUMPDIR", finish.dumpRoot, "Folder holding dump.NNNNNN/ folders")->required();
  app.add_option("--out", finish.outputFolder, "Image folder (optional with --movie)");
  app.add_option("--dumps", flags.dumps, "Dump numbers A:B[:STEP] (inclusive; A: and :B open-ended; A alone)");
  app.add_option("--span", flags.span, "Same as --dumps (older name)");
  app.add_option("--views", flags.views, "Views to finish, names or ids, comma-separated (default: all)");
  app.add_option("--format", flags.formats, "Image formats, comma-separated: png, ppm, exr")->capture_default_str();
  app.add_option("--png-bits", finish.pngBits, "PNG depth: 8 or 16")->capture_default_str();
  app.add_option("--png-compression", finish.pngCompression, "PNG zlib level: 0 (none) .. 9 (smallest); 1 is fast")
      ->capture_default_str();
  app.add_option("--tiles", flags.tiles, "Also write every image cut into RIGHTxDOWN tiles");
  app.add_option("--windows", finish.windowDegrees, "Also write lon/lat and sphere images as DEG x DEG windows");
  app.add_flag("--no-sphere", flags.noSphere, "Do not assemble lon/lat band + polar caps into a full sphere image");
  app.add_flag("--layers-opaque", flags.layersOpaque, "Put shell layers over the background (default: keep alpha)");
  app.add_option("--fan-in", finish.fanIn, "Compositing tree fan-in (0: flat, least memory)")->capture_default_str();
  app.add_option("--band-rows", finish.bandRows, "Finish big images this many rows at a time (0: whole)")->capture_default_str();
  app.add_option("--share", flags.share, "Do share I/N of the work (default: from Slurm array task and MPI rank)");
  app.add_flag("--overwrite", finish.overwrite, "Rewrite images even when they are newer than their dumps");
  app.add_flag("--follow", flags.follow, "Finish steps as a running simulation publishes them; keep VIEW.latest images");
  app.add_option("--poll", flags.pollSeconds, "--follow: seconds between looks at DUMPDIR")->capture_default_str();
  app.add_flag("-q,--quiet", flags.quiet, "No progress bar");
#if KILN_HAVE_FFMPEG
  cli::MovieFlags movie;
  app.add_option("--movie", movie.output, "Also encode the frames, composited in memory, into this movie");
  cli::addMovieFlags(&app, movie);
#endif
  if (const std::optional<int> status = cli::parseCommandLine(app, argc, argv)) return *status;

  return cli::runCommand("finish", [&]() -> int {
    const auto started = std::chrono::steady_clock::now();
    jobs::MpiSession mpi;
    finish.extensions = cli::splitList(flags.formats);
    if (!flags.dumps.empty() && !flags.span.empty()) throw InvalidArgument("give --dumps or --span, not both");
    finish.dumps = finish::parseDumpSpan(flags.dumps.empty() ? flags.span : flags.dumps);
    finish.views = cli::splitList(flags.views);
    finish.assembleSpheres = !flags.noSphere;
    finish.layersKeepAlpha = !flags.layersOpaque;
    if (!flags.tiles.empty()) std::tie(finish.tilesRight, finish.tilesDown) = cli::parseSize(flags.tiles, "--tiles");
    finish.share = jobs::shareFromEnvironment(mpi);
    finish.rank = mpi.rank();
    if (!flags.share.empty()) {
      const auto [index, count] = cli::parseShare(flags.share);
      finish.share = jobs::shareOfShare({index, count}, finish.share);
    }
    const bool root = mpi.rank() == 0;
    jobs::ProgressBar bar(
        fmt::format("finish{}", finish.share.count > 1 ? fmt::format(" [share {}/{}]", finish.share.index, finish.share.count)
                                                       : ""),
        root && !flags.quiet);
    finish.progress = [&](std::size_t done, std::size_t total, const finish::FinishSummary& s) {
      bar.update(done, total, fmt::format("{} written, {} skipped, {} failed", s.imagesWritten, s.imagesKept, s.itemsFailed));
    };
    finish.log = [&](const std::string& line) {
      bar.close();
      fmt::print(stderr, "kiln{}: {}\n", mpi.active() ? fmt::format("[rank {}]", mpi.rank()) : "", line);
    };
#if KILN_HAVE_FFMPEG
    std::unique_ptr<pipelines::MovieAssembler> assembler;
    std::string movieError;
    if (!movie.output.empty()) {
      if (flags.follow || finish.share.count > 1)
        throw InvalidArgument("--movie needs the whole span in one process (not --follow, MPI or a job array)");
      const std::vector<std::string> views = cli::splitList(movie.views);
      if (views.empty()) throw InvalidArgument("--movie needs --view NAME (which view to encode)");
      assembler = std::make_unique<pipelines::MovieAssembler>(movie.output, views, movie.columns,
                                                              pipelines::parseMissingFrames(movie.missing),
                                                              cli::movieOptions(movie), movie.poster, cli::progressLine);
      finish.onStep = [&](std::uint64_t dump, const std::vector<finish::FinishedImage>& images) {
        if (!movieError.empty()) return;
        std::map<std::string, const RgbaImage*> byName;
        for (const auto& f : images) byName[f.view->name] = f.image;
        try {
          assembler->addStep(dump, byName);
        } catch (const Error& e) {
          movieError = e.what();
        }
      };
    }
    if (finish.outputFolder.empty() && !assembler) throw InvalidArgument("kiln finish needs --out DIR, --movie FILE, or both");
#else
    if (finish.outputFolder.empty()) throw InvalidArgument("kiln finish needs --out DIR");
#endif
    finish::FinishSummary mine;
    // Whatever goes wrong on this rank, it still takes part in the job's
    // reduction below, so no rank is left waiting.
    try {
      if (flags.follow) {
        if (finish.share.count > 1) throw InvalidArgument("--follow runs as one process; expected no MPI or array");
        std::signal(SIGINT, requestStop);
        std::signal(SIGTERM, requestStop);
        jobs::FollowOptions f;
        f.finish = finish;
        f.finish.progress = {};
        f.pollSeconds = flags.pollSeconds;
        f.stop = &stopRequested;
        f.log = cli::progressLine;
        cli::progressLine(fmt::format("following {} (stops at {} or on Ctrl-C)", finish.dumpRoot.string(),
                                      formats::endMarkerPath(finish.dumpRoot).string()));
        mine = jobs::followDumps(f);
      } else {
        mine = finish::finishSpan(finish);
      }
    } catch (const std::exception& e) {
      if (!mpi.active() || mpi.size() == 1) throw;
      mine.failures.push_back(e.what());
      mine.itemsFailed++;
    }
    bar.close();
    if (mpi.size() > 1)
      for (std::string& failure : mine.failures) failure = fmt::format("rank {}: {}", mpi.rank(), failure);
    const finish::FinishSummary all = jobs::reduceSummary(mine, mpi);
    if (!root) return mine.ok() ? 0 : 1;
    const int status =
        report(all, finish.outputFolder, std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
#if KILN_HAVE_FFMPEG
    if (assembler) {
      if (!movieError.empty()) throw Error(movieError);
      cli::printMovieSummary(assembler->finish(), movie.output);
    }
#endif
    return status;
  });
}
