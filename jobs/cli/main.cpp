// SPDX-License-Identifier: Apache-2.0
// `kiln`: one binary, sub-commands. Each sub-command validates all of its
// arguments before doing any work. CLI11 lives in this file only (it is slow
// to compile).
#include <algorithm>
#include <atomic>
#include <csignal>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <span>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "kiln/core/error.h"
#include "kiln/finish/composite.h"
#include "kiln/finish/finish_span.h"
#include "kiln/finish/follow.h"
#include "kiln/jobs/finish_job.h"
#include "kiln/jobs/job_plan.h"
#include "kiln/jobs/mpi_session.h"
#include "kiln/jobs/progress.h"
#include "kiln/formats/dump.h"
#include "kiln/formats/image_io.h"
#include "kiln/jobs/accuracy.h"
#include "kiln/jobs/demo.h"
#if KILN_HAVE_EXPLORER
#include "kiln/explore/exploration.h"
#include "kiln/explore/server.h"
#endif
#include "kiln/jobs/features.h"
#if KILN_HAVE_FFMPEG
#include "kiln/jobs/movie_job.h"
#endif
#include "kiln/jobs/reference_scene.h"
#if KILN_HAVE_SOLVER_IO
#include "kiln/jobs/solver_render.h"
#endif
#include "kiln/render/renderer.h"

namespace {

void progressLine(const std::string& line) { fmt::print(stderr, "kiln: {}\n", line); }

int runDumpInfo(const std::vector<std::string>& files) {
  int status = 0;
  for (const std::string& file : files) {
    try {
      const kiln::formats::DumpReader dump(file);
      const auto& h = dump.header();
      std::size_t partials = 0;
      for (const auto& e : dump.index()) partials += e.type == kiln::formats::RecordType::Partial;
      fmt::print("{}: kiln dump {}.{}, dump {}, writer {} of {}, {} views, {} partials, {} bytes\n", file,
                 kiln::formats::kDumpFormatMajor, kiln::formats::kDumpFormatMinor, h.dumpNumber, h.writerIndex,
                 h.writerCount, dump.views().size(), partials, dump.fileBytes());
      for (const kiln::View& v : dump.views()) fmt::print("  {}\n", kiln::toString(v));
      std::uint64_t raw8 = 0;
      for (const auto& e : dump.index()) {
        if (e.type != kiln::formats::RecordType::Partial) continue;
        const kiln::PartialPlane p = dump.readPartial(e);
        const kiln::formats::PartialStorage s = dump.storageOf(e);
        raw8 += static_cast<std::uint64_t>(p.rect.area()) * 4;
        fmt::print("  partial: view {}, brick {}, layer {}, rect {}, {} of {} tiles stored, {}{}, {} pixel bytes{}\n",
                   p.viewId, p.brickId, p.layer, kiln::toString(p.rect), s.tilesStored, s.tilesTotal,
                   kiln::toString(s.precision), s.compressed ? "+zstd" : "", s.storedBytes, p.empty() ? " (empty)" : "");
      }
      if (raw8 > 0)
        fmt::print("  file / raw 8-bit RGBA rectangles ({} bytes): {:.3f}\n", raw8,
                   static_cast<double>(dump.fileBytes()) / static_cast<double>(raw8));
    } catch (const kiln::Error& e) {
      fmt::print(stderr, "kiln dump info: {}\n", e.what());
      status = 1;
    }
  }
  return status;
}

int runDumpVerify(const std::vector<std::string>& files) {
  int bad = 0;
  for (const std::string& file : files) {
    try {
      kiln::formats::DumpReader(file).verify();
      fmt::print("ok {}\n", file);
    } catch (const kiln::Error& e) {
      fmt::print("BAD {}\n", e.what());
      ++bad;
    }
  }
  fmt::print("{} of {} dump files verified\n", files.size() - static_cast<std::size_t>(bad), files.size());
  return bad == 0 ? 0 : 1;
}

int runCompare(const std::string& a, const std::string& b, double tolerance) {
  const kiln::RgbaImage x = kiln::formats::readImage(a), y = kiln::formats::readImage(b);
  if (x.width != y.width || x.height != y.height)
    throw kiln::InvalidArgument(fmt::format("{} is {}x{} but {} is {}x{}", a, x.width, x.height, b, y.width, y.height));
  double worst = 0;
  long long over = 0;
  for (std::size_t i = 0; i < x.pixels.size(); ++i) {
    const kiln::PremultipliedRgba &p = x.pixels[i], &q = y.pixels[i];
    const double d = std::max({std::abs(p.r - q.r), std::abs(p.g - q.g), std::abs(p.b - q.b), std::abs(p.a - q.a)});
    worst = std::max(worst, d);
    over += d > tolerance + 1e-6;  // 8-bit files: allow for float rounding of a whole step
  }
  fmt::print("{} vs {}: max channel difference {:.5f} ({:.2f}/255), {} of {} pixels above {:.5f}\n", a, b, worst,
             worst * 255, over, x.pixels.size(), tolerance);
  return worst <= tolerance + 1e-6 ? 0 : 1;
}

// "FIRST:LAST", either side may be empty.
std::vector<std::string> splitList(const std::string& text, char separator = ',') {
  std::vector<std::string> items;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t at = text.find(separator, start);
    const std::string item = text.substr(start, at == std::string::npos ? std::string::npos : at - start);
    if (!item.empty()) items.push_back(item);
    if (at == std::string::npos) break;
    start = at + 1;
  }
  return items;
}

#if KILN_HAVE_FFMPEG
struct MovieFlags {
  std::string output, views, poster, missing = "error", chroma = "420", fit, background = "0,0,0", codec,
                                      preset = "medium", bitRate;
  int fps = 30, crf = -1, columns = 0, threads = 0;
  bool lossless = false;
};

void addMovieFlags(CLI::App* cmd, MovieFlags& f) {
  cmd->add_option("--view", f.views, "View(s) to show, comma-separated; several tile into one frame");
  cmd->add_option("--columns", f.columns, "Tiles per row when several views are shown (default: all in one row)");
  cmd->add_option("--fps", f.fps, "Frames per second")->capture_default_str();
  cmd->add_option("--crf", f.crf, "Constant quality (lower is better); default: the codec's");
  cmd->add_option("--bitrate", f.bitRate, "Target bit rate instead of --crf, e.g. 5M or 800k");
  cmd->add_option("--preset", f.preset, "Speed: ultrafast .. veryslow")->capture_default_str();
  cmd->add_option("--fit", f.fit, "Scale to fit within WxH (keeps the aspect, even sizes)");
  cmd->add_option("--chroma", f.chroma, "420, 444 or rgb (4:2:0 smears thin colormap lines)")->capture_default_str();
  cmd->add_flag("--lossless", f.lossless, "FFV1 in .mkv, bit-exact RGB");
  cmd->add_option("--codec", f.codec, "libvpx-vp9, libx264, libx265, libsvtav1, libaom-av1, ffv1 (default by container)");
  cmd->add_option("--background", f.background, "Opaque background R,G,B in 0..1")->capture_default_str();
  cmd->add_option("--poster", f.poster, "Also write the first frame as this PNG");
  cmd->add_option("--missing", f.missing, "A missing frame: error, skip or hold (repeat the previous)")->capture_default_str();
  cmd->add_option("--threads", f.threads, "Encoder threads (0: automatic)")->capture_default_str();
}

kiln::formats::MovieOptions movieOptions(const MovieFlags& f) {
  kiln::formats::MovieOptions o;
  o.codec = f.codec;
  o.framesPerSecond = f.fps;
  o.crf = f.crf;
  o.preset = f.preset;
  o.lossless = f.lossless;
  o.threads = f.threads;
  if (f.chroma == "420") o.chroma = kiln::formats::ChromaFormat::Yuv420;
  else if (f.chroma == "444") o.chroma = kiln::formats::ChromaFormat::Yuv444;
  else if (f.chroma == "rgb") o.chroma = kiln::formats::ChromaFormat::Rgb;
  else throw kiln::InvalidArgument(fmt::format("--chroma '{}': expected 420, 444 or rgb", f.chroma));
  if (!f.fit.empty() && std::sscanf(f.fit.c_str(), "%dx%d", &o.fitWidth, &o.fitHeight) != 2)
    throw kiln::InvalidArgument(fmt::format("--fit '{}': expected WxH, e.g. 1920x1080", f.fit));
  if (!f.bitRate.empty()) {
    char unit = 0;
    double value = 0;
    const int n = std::sscanf(f.bitRate.c_str(), "%lf%c", &value, &unit);
    const double scale = unit == 'k' || unit == 'K' ? 1e3 : unit == 'M' || unit == 'm' ? 1e6 : 1;
    if (n < 1 || value <= 0) throw kiln::InvalidArgument(fmt::format("--bitrate '{}': expected e.g. 5M or 800k", f.bitRate));
    o.bitRate = static_cast<std::int64_t>(value * scale);
  }
  float r = 0, g = 0, b = 0;
  if (std::sscanf(f.background.c_str(), "%f,%f,%f", &r, &g, &b) != 3)
    throw kiln::InvalidArgument(fmt::format("--background '{}': expected R,G,B in 0..1", f.background));
  o.background = {r, g, b, 1.0f};
  return o;
}

void printMovieSummary(const kiln::jobs::MovieSummary& s, const std::string& path) {
  fmt::print("movie {}: {} frames, {}x{} {}, {:.2f} s at {:.0f} fps, {} bytes ({:.0f} kbit/s); encoded at {:.1f} frames/s\n",
             path, s.frames, s.width, s.height, s.codec, s.durationSeconds,
             s.durationSeconds > 0 ? s.frames / s.durationSeconds : 0.0, s.bytes,
             s.durationSeconds > 0 ? static_cast<double>(s.bytes) * 8e-3 / s.durationSeconds : 0.0,
             s.frames / std::max(s.seconds, 1e-9));
  if (s.held > 0) fmt::print("  {} frames held (repeat the previous frame)\n", s.held);
  if (!s.missing.empty()) fmt::print("  missing: {}\n", fmt::join(s.missing, ", "));
  if (!s.skipped.empty()) fmt::print("  dump steps left out: {}\n", fmt::join(s.skipped, ", "));
}
#endif

}  // namespace

struct FinishFlags {
  std::string formats, dumps, span, views, tiles, share;
  bool follow, noSphere, layersOpaque, quiet;
  double pollSeconds;
};

std::atomic<bool> stopRequested{false};
extern "C" void requestStop(int) { stopRequested = true; }

int reportFinish(const kiln::finish::FinishSummary& s, const std::filesystem::path& folder, double seconds) {
  const double mib = static_cast<double>(s.pixelBytes) / (1 << 20);
  fmt::print("finished {} of {} (dump, view) items in {:.2f} s: {} images written, {} skipped (up to date), {} failed; "
             "{} partials, {:.1f} MiB of partial pixels ({:.1f} MiB/s){}\n",
             s.itemsFinished + s.itemsSkipped, s.items, seconds, s.imagesWritten, s.imagesKept, s.itemsFailed,
             s.partials, mib, seconds > 0 ? mib / seconds : 0.0, folder.empty() ? "" : ", in " + folder.string());
  if (s.nonFinitePixels > 0) fmt::print("warning: {} non-finite pixels replaced\n", s.nonFinitePixels);
  if (!s.ok()) {
    fmt::print(stderr, "kiln finish: {} items failed (images of other items were written):\n", s.failures.size());
    for (const std::string& f : s.failures) fmt::print(stderr, "  {}\n", f);
    return 1;
  }
  return 0;
}

int runFinish(kiln::finish::FinishOptions& finish, const FinishFlags& flags
#if KILN_HAVE_FFMPEG
              , MovieFlags* finishMovie
#endif
) {
  const auto started = std::chrono::steady_clock::now();
  kiln::jobs::MpiSession mpi;
  finish.extensions = splitList(flags.formats);
  if (!flags.dumps.empty() && !flags.span.empty()) throw kiln::InvalidArgument("give --dumps or --span, not both");
  finish.dumps = kiln::finish::parseDumpSpan(flags.dumps.empty() ? flags.span : flags.dumps);
  finish.views = splitList(flags.views);
  finish.assembleSpheres = !flags.noSphere;
  finish.layersKeepAlpha = !flags.layersOpaque;
  if (!flags.tiles.empty() && std::sscanf(flags.tiles.c_str(), "%dx%d", &finish.tilesRight, &finish.tilesDown) != 2)
    throw kiln::InvalidArgument(fmt::format("--tiles '{}': expected RIGHTxDOWN, e.g. 4x2", flags.tiles));
  finish.share = kiln::jobs::shareFromEnvironment(mpi);
  if (!flags.share.empty()) {
    unsigned index = 0, count = 0;
    if (std::sscanf(flags.share.c_str(), "%u/%u", &index, &count) != 2 || count == 0 || index >= count)
      throw kiln::InvalidArgument(fmt::format("--share '{}': expected I/N with 0 <= I < N", flags.share));
    finish.share = {index * finish.share.count + finish.share.index, count * finish.share.count};
  }
  const bool root = mpi.rank() == 0;
  kiln::jobs::ProgressBar bar(fmt::format("finish{}", finish.share.count > 1 ? fmt::format(" [share {}/{}]",
                                                                                finish.share.index, finish.share.count)
                                                                             : ""),
                              root && !flags.quiet);
  finish.progress = [&](std::size_t done, std::size_t total, const kiln::finish::FinishSummary& s) {
    bar.update(done, total, fmt::format("{} written, {} skipped, {} failed", s.imagesWritten, s.imagesKept, s.itemsFailed));
  };
  finish.log = [&](const std::string& line) {
    bar.close();
    fmt::print(stderr, "kiln{}: {}\n", mpi.active() ? fmt::format("[rank {}]", mpi.rank()) : "", line);
  };
#if KILN_HAVE_FFMPEG
  std::unique_ptr<kiln::jobs::MovieAssembler> assembler;
  std::string movieError;
  if (!finishMovie->output.empty()) {
    if (flags.follow || finish.share.count > 1)
      throw kiln::InvalidArgument("--movie needs the whole span in one process (not --follow, MPI or a job array)");
    const std::vector<std::string> views = splitList(finishMovie->views);
    if (views.empty()) throw kiln::InvalidArgument("--movie needs --view NAME (which view to encode)");
    assembler = std::make_unique<kiln::jobs::MovieAssembler>(
        finishMovie->output, views, finishMovie->columns, kiln::jobs::parseMissingFrames(finishMovie->missing),
        movieOptions(*finishMovie), finishMovie->poster, progressLine);
    finish.onStep = [&](std::uint64_t dump, const std::vector<kiln::finish::FinishedImage>& images) {
      if (!movieError.empty()) return;
      std::map<std::string, const kiln::RgbaImage*> byName;
      for (const auto& f : images) byName[f.view->name] = f.image;
      try {
        assembler->addStep(dump, byName);
      } catch (const kiln::Error& e) {
        movieError = e.what();
      }
    };
  }
  if (finish.outputFolder.empty() && !assembler)
    throw kiln::InvalidArgument("kiln finish needs --out DIR, --movie FILE, or both");
#else
  if (finish.outputFolder.empty()) throw kiln::InvalidArgument("kiln finish needs --out DIR");
#endif
  kiln::finish::FinishSummary mine;
  if (flags.follow) {
    if (finish.share.count > 1) throw kiln::InvalidArgument("--follow runs as one process; expected no MPI or array");
    std::signal(SIGINT, requestStop);
    std::signal(SIGTERM, requestStop);
    kiln::finish::FollowOptions f;
    f.finish = finish;
    f.finish.progress = {};
    f.pollSeconds = flags.pollSeconds;
    f.stop = &stopRequested;
    f.log = progressLine;
    progressLine(fmt::format("following {} (stops at {} or on Ctrl-C)", finish.dumpRoot.string(),
                             kiln::formats::endMarkerPath(finish.dumpRoot).string()));
    mine = kiln::finish::followDumps(f);
  } else {
    mine = kiln::finish::finishSpan(finish);
  }
  bar.close();
  const kiln::finish::FinishSummary all = kiln::jobs::reduceSummary(mine, mpi);
  if (!root) return mine.ok() ? 0 : 1;
  int status = reportFinish(all, finish.outputFolder,
                            std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
#if KILN_HAVE_FFMPEG
  if (assembler) {
    if (!movieError.empty()) throw kiln::Error(movieError);
    printMovieSummary(assembler->finish(), finishMovie->output);
  }
#endif
  return status;
}

int main(int argc, char** argv) {
  CLI::App app{"kiln: in-situ volume rendering of Cartesian-grid simulations, from bricks to images"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("kiln ") + KILN_VERSION);

  // kiln demo
  kiln::jobs::DemoOptions demo;
  std::string bricks = "2x2x2", imageSize = "512x512", formats = "png,ppm";
  auto* demoCmd = app.add_subcommand("demo", "Render the analytic star split into bricks, dump, and finish images");
  demoCmd->add_option("--out", demo.outputFolder, "Output folder (dumps/ and images/ go inside)")->capture_default_str();
  demoCmd->add_option("--bricks", bricks, "Brick split NXxNYxNZ (uneven sizes allowed)")->capture_default_str();
  demoCmd->add_option("--grid", demo.gridCells, "Cells per side of the global grid")->capture_default_str();
  demoCmd->add_option("--image", imageSize, "Image size WxH")->capture_default_str();
  demoCmd->add_option("--dumps", demo.dumps, "Number of dump steps (the star evolves)")->capture_default_str();
  demoCmd->add_option("--threads", demo.threads, "Render threads per brick (0: all)")->capture_default_str();
  demoCmd->add_option("--format", formats, "Image formats, comma-separated: png, ppm, exr")->capture_default_str();
  demoCmd->add_flag("--movie,!--no-movie", demo.movie, "Also encode OUT/star.webm from the images (FFmpeg builds)");
  demoCmd->add_flag("--gallery", demo.gallery, "Every view kind: lon/lat, polar caps, a cut hemisphere, a stereo pair");

  // kiln finish
  kiln::finish::FinishOptions finish;
  std::string finishFormats = "png", finishDumps, span, finishViews, finishTiles, finishShare;
  bool follow = false, noSphere = false, layersOpaque = false, quiet = false;
  double pollSeconds = 0.5;
  auto* finishCmd = app.add_subcommand("finish", "Composite the dumps of a span of dump steps into images");
  finishCmd->add_option("DUMPDIR", finish.dumpRoot, "Folder holding dump.NNNNNN/ folders")->required();
  finishCmd->add_option("--out", finish.outputFolder, "Image folder (optional with --movie)");
  finishCmd->add_option("--dumps", finishDumps, "Dump numbers A:B[:STEP] (inclusive; A: and :B open-ended; A alone)");
  finishCmd->add_option("--span", span, "Same as --dumps FIRST:LAST (older name)");
  finishCmd->add_option("--views", finishViews, "Views to finish, names or ids, comma-separated (default: all)");
  finishCmd->add_option("--format", finishFormats, "Image formats, comma-separated: png, ppm, exr")->capture_default_str();
  finishCmd->add_option("--png-bits", finish.pngBits, "PNG depth: 8 or 16")->capture_default_str();
  finishCmd->add_option("--tiles", finishTiles, "Also write every image cut into RIGHTxDOWN tiles");
  finishCmd->add_option("--windows", finish.windowDegrees, "Also write lon/lat and sphere images as DEG x DEG windows");
  finishCmd->add_flag("--no-sphere", noSphere, "Do not assemble lon/lat band + polar caps into a full sphere image");
  finishCmd->add_flag("--layers-opaque", layersOpaque, "Put shell layers over the background (default: keep alpha)");
  finishCmd->add_option("--fan-in", finish.fanIn, "Compositing tree fan-in (0: flat, least memory)")->capture_default_str();
  finishCmd->add_option("--band-rows", finish.bandRows, "Finish big images this many rows at a time (0: whole)")->capture_default_str();
  finishCmd->add_option("--share", finishShare, "Do share I/N of the work (default: from Slurm array task and MPI rank)");
  finishCmd->add_flag("--overwrite", finish.overwrite, "Rewrite images even when they are newer than their dumps");
  finishCmd->add_flag("--follow", follow, "Finish steps as a running simulation publishes them; keep VIEW.latest images");
  finishCmd->add_option("--poll", pollSeconds, "--follow: seconds between looks at DUMPDIR")->capture_default_str();
  finishCmd->add_flag("-q,--quiet", quiet, "No progress bar");
#if KILN_HAVE_FFMPEG
  MovieFlags finishMovie;
  finishCmd->add_option("--movie", finishMovie.output, "Also encode the frames, composited in memory, into this movie");
  addMovieFlags(finishCmd, finishMovie);

  // kiln movie IMAGEDIR -o OUT | kiln movie concat SEGMENTS -o OUT
  MovieFlags movie;
  std::string movieFolder, movieSpan;
  std::vector<std::string> segments;
  auto* movieCmd = app.add_subcommand("movie", "Encode the images of a view (or tiled views) into webm/mp4/mkv");
  movieCmd->add_option("IMAGEDIR", movieFolder, "Folder of VIEW.NNNNNN.png images");
  movieCmd->add_option("-o,--output", movie.output, "Movie file: .webm (VP9), .mp4 (H.264), .mkv (FFV1)");
  movieCmd->add_option("--span", movieSpan, "Dump numbers FIRST:LAST (inclusive)");
  addMovieFlags(movieCmd, movie);
  std::string concatOutput;
  auto* concatCmd = movieCmd->add_subcommand("concat", "Join segments in the given order without re-encoding");
  concatCmd->add_option("SEGMENT", segments, "Movie segments, in dump order")->required();
  concatCmd->add_option("-o,--output", concatOutput, "Joined movie")->required();
#endif

  // kiln jobs slurm | plan
  auto* jobsCmd = app.add_subcommand("jobs", "Plan finish jobs, write Slurm scripts")->require_subcommand(1);
  kiln::jobs::SlurmJob slurm;
  std::string slurmDumps, slurmViews, slurmFormats = "png", slurmRoot, slurmOut, slurmScriptPath;
  std::vector<std::string> slurmExtra;
  auto* slurmCmd = jobsCmd->add_subcommand("slurm", "Write an sbatch script: a job array finishing a span in shares");
  slurmCmd->add_option("DUMPDIR", slurmRoot, "Dump folder")->required();
  slurmCmd->add_option("--out", slurmOut, "Image folder")->required();
  slurmCmd->add_option("--dumps", slurmDumps, "Dump numbers A:B[:STEP]");
  slurmCmd->add_option("--views", slurmViews, "Views, comma-separated");
  slurmCmd->add_option("--format", slurmFormats, "Image formats")->capture_default_str();
  slurmCmd->add_option("--tasks", slurm.arrayTasks, "Array tasks")->capture_default_str();
  slurmCmd->add_option("--ranks", slurm.ranksPerTask, "MPI ranks per task (srun --mpi=pmix)")->capture_default_str();
  slurmCmd->add_option("--cpus", slurm.cpusPerRank, "Cores per rank (OpenMP threads)")->capture_default_str();
  slurmCmd->add_option("--partition", slurm.partition, "Slurm partition");
  slurmCmd->add_option("--time", slurm.timeLimit, "Time limit, e.g. 01:00:00");
  slurmCmd->add_option("--log-folder", slurm.logFolder, "Where each task writes its log");
  slurmCmd->add_option("--script", slurmScriptPath, "Write the script here (default: print it)");
  slurmCmd->add_option("--finish-args", slurmExtra, "More arguments for kiln finish (e.g. --tiles 4x2)");
  kiln::jobs::RunShape planShape;
  bool planPaper = false;
  std::vector<std::string> planViews;
  std::string planPrecision = "f16", planFinishRanks;
  auto* planCmd = jobsCmd->add_subcommand("plan", "Predict dump bytes, files, finish memory and time from measured rates");
  planCmd->add_flag("--paper", planPaper, "The Srend paper's 110,592-rank, 216-team PPMstar run");
  planCmd->add_option("--ranks", planShape.ranks, "Solver ranks (bricks)")->capture_default_str();
  planCmd->add_option("--teams", planShape.teams, "Team writers (dump files per step)")->capture_default_str();
  planCmd->add_option("--view", planViews, "WxH[xLAYERS][*COUNT], repeatable (default 1024x512)");
  planCmd->add_option("--precision", planPrecision, "Partial precision: u8, u16, f16, f32")->capture_default_str();
  planCmd->add_option("--finish-ranks", planFinishRanks, "Finish rank counts to predict, comma-separated");

#if KILN_HAVE_EXPLORER
  // kiln explore build | info | range | serve | export
  auto* exploreCmd = app.add_subcommand("explore", "Shell exploration files: build, range composites, browser explorer")
                         ->require_subcommand(1);
  kiln::explore::BuildOptions exploreBuild;
  std::string exploreDumps, explorePrecision = "f16", exploreShells, exploreRanges, exploreMovie;
  std::uint64_t exploreDump = 0;
  std::filesystem::path exploreFile, exploreOut;
  std::vector<std::filesystem::path> exploreFiles;
  kiln::explore::ServeOptions exploreServe;
  auto* buildCmd = exploreCmd->add_subcommand("build", "Write every shell of a view for a span of dumps into an HDF5 file");
  buildCmd->add_option("DUMPDIR", exploreBuild.dumpRoot, "Dump folder")->required();
  buildCmd->add_option("--view", exploreBuild.view, "The shell view's name")->required();
  buildCmd->add_option("-o,--output", exploreBuild.output, "Exploration file (.h5)")->required();
  buildCmd->add_option("--dumps", exploreDumps, "Dump numbers A:B[:STEP]");
  buildCmd->add_option("--variable", exploreBuild.variable, "What the shells show (default: the view name)");
  buildCmd->add_option("--precision", explorePrecision, "Stored layers: u8, u16, f16, f32")->capture_default_str();
  buildCmd->add_flag("--append", exploreBuild.append, "Add the dumps to an existing file");
  auto* infoCmd = exploreCmd->add_subcommand("info", "What an exploration file holds");
  infoCmd->add_option("FILE", exploreFile, "Exploration file")->required();
  auto* rangeCmd = exploreCmd->add_subcommand("range", "Composite shells I..J of one dump into an image");
  rangeCmd->add_option("FILE", exploreFile, "Exploration file")->required();
  rangeCmd->add_option("--dump", exploreDump, "Dump number")->required();
  rangeCmd->add_option("--shells", exploreShells, "I:J (0 innermost, inclusive)")->required();
  rangeCmd->add_option("--out", exploreOut, "Image (.png, .ppm, .exr)")->required();
  auto* serveCmd = exploreCmd->add_subcommand("serve", "Serve the browser explorer (and a live gallery) on localhost");
  serveCmd->add_option("FILE", exploreServe.files, "Exploration files: one, or two variables side by side");
  serveCmd->add_option("--gallery", exploreServe.gallery, "A finish output folder: show its newest image per view");
  serveCmd->add_option("--port", exploreServe.port, "Port (0: any free one)")->capture_default_str();
  serveCmd->add_option("--host", exploreServe.host, "Address to listen on")->capture_default_str();
  serveCmd->add_option("--max-width", exploreServe.maxWidth, "Reduce wider layers for the browser")->capture_default_str();
  auto* exportCmd = exploreCmd->add_subcommand("export", "Write shell ranges as PNG images (and movies) for plain viewers");
  exportCmd->add_option("FILE", exploreFile, "Exploration file")->required();
  exportCmd->add_option("--out", exploreOut, "Folder")->required();
  exportCmd->add_option("--ranges", exploreRanges, "I:J,I:J,... (default: every contiguous range)");
  exportCmd->add_option("--dumps", exploreDumps, "Dump numbers A:B[:STEP]");
  exportCmd->add_option("--movie", exploreMovie, "Also one movie per range over the dumps: mp4, webm or mkv");
#endif

  // kiln bench accuracy
  auto* benchCmd = app.add_subcommand("bench", "Measurements")->require_subcommand(1);
  kiln::jobs::AccuracyOptions accuracy;
  accuracy.scene = "../shared/bench/scene.json";
  std::filesystem::path accuracyOut = "accuracy";
  auto* accuracyCmd = benchCmd->add_subcommand("accuracy", "Time and error of every accuracy knob on the reference scene");
  accuracyCmd->add_option("--scene", accuracy.scene, "The reference scene")->capture_default_str();
  accuracyCmd->add_option("--cells", accuracy.cells, "Cells per side the analytic volumes are sampled on")->capture_default_str();
  accuracyCmd->add_option("--size", accuracy.size, "Image width and height")->capture_default_str();
  accuracyCmd->add_option("--opacity-scale", accuracy.opacityScale, "Scene opacity scale (0.05: the thin variant)")
      ->capture_default_str();
  accuracyCmd->add_option("--repeats", accuracy.repeats, "Timed runs per point (the best counts)")->capture_default_str();
  accuracyCmd->add_option("--out", accuracyOut, "Folder for accuracy.csv and accuracy.md")->capture_default_str();

  // kiln dump info | verify
  std::vector<std::string> dumpFiles;
  auto* dumpCmd = app.add_subcommand("dump", "Inspect dump files");
  dumpCmd->require_subcommand(1);
  auto* dumpInfo = dumpCmd->add_subcommand("info", "Views, partials, sizes, precision and compression ratio");
  dumpInfo->add_option("FILE", dumpFiles, "Dump files (*.kiln)")->required();
  auto* dumpVerify = dumpCmd->add_subcommand("verify", "Check structure and every checksum; exit 1 if any file is bad");
  dumpVerify->add_option("FILE", dumpFiles, "Dump files (*.kiln)")->required();

  // kiln compare
  std::string compareA, compareB;
  double tolerance = 1.0 / 255;
  auto* compareCmd = app.add_subcommand("compare", "Largest per-channel difference of two images; exit 1 above the tolerance");
  compareCmd->add_option("A", compareA, "Image")->required();
  compareCmd->add_option("B", compareB, "Image")->required();
  compareCmd->add_option("--tolerance", tolerance, "Largest allowed difference (0..1)")->capture_default_str();

#if KILN_HAVE_SOLVER_IO
  // kiln render INPUT --var NAME ...
  kiln::jobs::SolverRenderOptions render;
  std::string renderOrder = "C", renderRange, renderLog, renderSymmetric, renderPercentiles, renderBricks, renderSpacing,
              renderImageSize;
  auto* renderCmd = app.add_subcommand("render", "Render a variable of solver output (netCDF WRF/CM1, HDF5) into dumps or an image");
  renderCmd->add_option("INPUT", render.input, "FILE.nc, or FILE.h5:/group/dataset");
  renderCmd->add_option("--var", render.variable, "NAME, A+B+C (e.g. QCLOUD+QRAIN+QICE), speed(U,V,W) or wind");
  kiln::jobs::SceneRenderOptions scene;
  renderCmd->add_option("--scene", scene.scene, "A reference scene (../shared/bench/scene.json format) instead of INPUT");
  renderCmd->add_option("--volume", scene.volume, "The scene's volume: a raw file in its layout, or ml / star (analytic)");
  renderCmd->add_option("--opacity-scale", scene.opacityScale, "Scene opacity factor (the 'thin' variant is 0.05)")
      ->capture_default_str();
  renderCmd->add_option("--repeat", scene.repeat, "Render the scene R times; print one JSON line with the best time");
  renderCmd->add_option("--time", render.times, "Time index T, A:B or all (dump number = time index)")->capture_default_str();
  renderCmd->add_option("--views", render.viewsFile, "Views file (TOML); default: one oblique view of the domain");
  renderCmd->add_option("--out", render.dumpRoot, "Dump folder for kiln finish");
  renderCmd->add_option("--image", render.image, "Also finish the first view straight into this image");
  renderCmd->add_option("--size", renderImageSize, "Image size WxH for views that do not set it (default 800x600)");
  renderCmd->add_option("--range", renderRange, "Value range LOW:HIGH mapped onto the colour map");
  renderCmd->add_option("--log", renderLog, "Log scale; LOW:HIGH in data units, or 'auto' (percentiles)");
  renderCmd->add_option("--symmetric", renderSymmetric, "Signed field: range -M:M with M given or 'auto'; diverging map");
  renderCmd->add_option("--percentiles", renderPercentiles, "Automatic range from percentiles LOW:HIGH (default 1:99)");
  renderCmd->add_option("--colormap", render.colormap, "viridis, magma, inferno, plasma, cividis, coolwarm, grey")->capture_default_str();
  renderCmd->add_option("--colormap-file", render.colormapFile, "Lines 'f r g b [a]', or 256 lines 'r g b [a]'");
  renderCmd->add_option("--opacity", render.opacity, "Opacity per cell at the top of the range")->capture_default_str();
  renderCmd->add_option("--bricks", renderBricks, "Split NXxNYxNZ as solver ranks would (default: bricks of ~96 cells)");
  renderCmd->add_option("--spacing", renderSpacing, "Cell size DX,DY,DZ overriding the file's");
  renderCmd->add_option("--vertical-scale", render.verticalScale, "Stretch the vertical cell size")->capture_default_str();
  renderCmd->add_option("--order", renderOrder, "HDF5 dimension order: C (x last) or F (x first)")->capture_default_str();
  renderCmd->add_option("--threads", render.threads, "Render threads (0: all)")->capture_default_str();

  // kiln example wrf|cm1 OUT.nc
  std::string exampleKind, exampleOut;
  auto* exampleCmd = app.add_subcommand("example", "Write a small synthetic solver file (wrf or cm1 layout) to try kiln render");
  exampleCmd->add_option("KIND", exampleKind, "wrf or cm1")->required();
  exampleCmd->add_option("OUT", exampleOut, "netCDF file to write")->required();
#endif

  app.add_subcommand("renderers", "List the registered renderer plugins");
  app.add_subcommand("features", "Print what this build has in it, with library versions");

  CLI11_PARSE(app, argc, argv);

  try {
    const auto start = std::chrono::steady_clock::now();
    const auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
    if (demoCmd->parsed()) {
      demo.bricks = kiln::jobs::parseBrickCounts(bricks);
      if (std::sscanf(imageSize.c_str(), "%dx%d", &demo.width, &demo.height) != 2)
        throw kiln::InvalidArgument(fmt::format("--image '{}': expected WxH, e.g. 512x512", imageSize));
      demo.extensions = splitList(formats);
      const kiln::jobs::DemoSummary s = kiln::jobs::runDemo(demo, progressLine);
      fmt::print("rendered {} bricks into {} dump files in {:.2f} s of render time\n", s.bricks, s.dumpFiles,
                 s.renderSeconds);
      const int status = reportFinish(s.finish, s.imageFolder, elapsed());
#if KILN_HAVE_FFMPEG
      if (status == 0 && demo.movie && std::find(demo.extensions.begin(), demo.extensions.end(), "png") != demo.extensions.end()) {
        kiln::jobs::MovieFolderOptions m;
        m.imageFolder = s.imageFolder;
        m.views = {"star"};
        m.output = demo.outputFolder / "star.webm";
        m.movie.framesPerSecond = 8;
        m.movie.preset = "fast";
        printMovieSummary(kiln::jobs::makeMovieFromFolder(m), m.output.string());
      }
#endif
      return status;
    }
    if (finishCmd->parsed()) return runFinish(finish, FinishFlags{finishFormats, finishDumps, span, finishViews,
                                                         finishTiles, finishShare, follow, noSphere, layersOpaque,
                                                         quiet, pollSeconds}
#if KILN_HAVE_FFMPEG
                                              , &finishMovie
#endif
                                              );
#if KILN_HAVE_FFMPEG
    if (concatCmd->parsed()) {
      std::vector<std::filesystem::path> paths(segments.begin(), segments.end());
      kiln::formats::concatMovies(paths, concatOutput);
      fmt::print("joined {} segments into {} ({} bytes)\n", segments.size(), concatOutput,
                 std::filesystem::file_size(concatOutput));
      return 0;
    }
    if (movieCmd->parsed()) {
      if (movieFolder.empty() || movie.output.empty())
        throw kiln::InvalidArgument("kiln movie needs IMAGEDIR and -o OUT (or: kiln movie concat SEGMENTS -o OUT)");
      kiln::jobs::MovieFolderOptions o;
      o.imageFolder = movieFolder;
      o.views = splitList(movie.views);
      o.columns = movie.columns;
      const kiln::finish::DumpSpan movieDumps = kiln::finish::parseDumpSpan(movieSpan);
      if (movieDumps.step != 1) throw kiln::InvalidArgument(fmt::format("--span '{}': a movie takes every dump; expected A:B", movieSpan));
      o.firstDump = movieDumps.first, o.lastDump = movieDumps.last;
      o.missing = kiln::jobs::parseMissingFrames(movie.missing);
      o.output = movie.output;
      o.poster = movie.poster;
      o.movie = movieOptions(movie);
      o.progress = progressLine;
      printMovieSummary(kiln::jobs::makeMovieFromFolder(o), movie.output);
      return 0;
    }
#endif
#if KILN_HAVE_SOLVER_IO
    if (exampleCmd->parsed()) {
      kiln::formats::SyntheticStorm storm;
      storm.nx = 96, storm.ny = 80, storm.nz = 40, storm.times = 3;
      if (exampleKind == "wrf") kiln::formats::writeWrfExample(exampleOut, storm);
      else if (exampleKind == "cm1") kiln::formats::writeCm1Example(exampleOut, storm);
      else throw kiln::InvalidArgument(fmt::format("example '{}': expected wrf or cm1", exampleKind));
      fmt::print("wrote {} ({} layout, {}x{}x{} cells, {} times)\n", exampleOut, exampleKind, storm.nx, storm.ny, storm.nz,
                 storm.times);
      return 0;
    }
    if (renderCmd->parsed() && !scene.scene.empty()) {
      if (scene.volume.empty()) throw kiln::InvalidArgument("--scene needs --volume FILE.raw (or ml / star)");
      if (!renderBricks.empty()) scene.bricks = kiln::jobs::parseBrickCounts(renderBricks);
      scene.threads = render.threads;
      scene.image = render.image;
      scene.dumpRoot = render.dumpRoot;
      if (scene.image.empty() && scene.dumpRoot.empty() && scene.repeat == 0)
        throw kiln::InvalidArgument("kiln render --scene needs --image FILE, --out DUMPDIR or --repeat R");
      const kiln::jobs::SceneRenderSummary r = kiln::jobs::renderScene(scene);
      if (scene.repeat > 0)
        fmt::print("{{\"tool\": \"kiln\", \"scene\": \"{}\", \"volume\": \"{}\", \"alpha_scale\": {}, \"threads\": {}, "
                   "\"bricks\": \"{}x{}x{}\", \"runs\": {}, \"best_s\": {:.5f}, \"samples\": {:.0f}, \"samples_taken\": {}}}\n",
                   scene.scene.string(), scene.volume, scene.opacityScale, scene.threads, scene.bricks[0], scene.bricks[1],
                   scene.bricks[2], r.runs, r.bestSeconds, r.nominalSamples, r.samplesTaken);
      if (!scene.image.empty()) fmt::print(stderr, "kiln: image {}\n", scene.image.string());
      return 0;
    }
    if (renderCmd->parsed()) {
      if (render.input.empty() || render.variable.empty())
        throw kiln::InvalidArgument("kiln render needs INPUT and --var NAME (or --scene SCENE.json --volume FILE)");
      // Under mpirun every rank reads and renders its own brick.
      kiln::jobs::MpiSession mpi;
      const int worldRank = mpi.rank();
      if (worldRank != 0) render.progress = {};
      else render.progress = progressLine;
      const auto pair = [](const std::string& text, const char* flag) {
        double a = 0, b = 0;
        if (std::sscanf(text.c_str(), "%lf:%lf", &a, &b) != 2)
          throw kiln::InvalidArgument(fmt::format("{} '{}': expected LOW:HIGH", flag, text));
        return std::pair{a, b};
      };
      auto& sc = render.scaling;
      if (!renderRange.empty()) {
        sc.mode = kiln::jobs::Scaling::Mode::Range;
        const auto [a, b] = pair(renderRange, "--range");
        sc.low = a, sc.high = b;
      }
      if (!renderLog.empty()) {
        sc.mode = kiln::jobs::Scaling::Mode::Log;
        if (renderLog != "auto") {
          const auto [a, b] = pair(renderLog, "--log");
          sc.low = a, sc.high = b;
        }
      }
      if (!renderSymmetric.empty()) {
        sc.mode = kiln::jobs::Scaling::Mode::Symmetric;
        if (renderSymmetric != "auto") sc.high = std::stod(renderSymmetric);
      }
      if (!renderPercentiles.empty()) std::tie(sc.lowPercentile, sc.highPercentile) = pair(renderPercentiles, "--percentiles");
      if (!renderBricks.empty()) render.bricks = kiln::jobs::parseBrickCounts(renderBricks);
      if (!renderSpacing.empty()) {
        std::array<double, 3> h{};
        if (std::sscanf(renderSpacing.c_str(), "%lf,%lf,%lf", &h[0], &h[1], &h[2]) != 3 || !(h[0] > 0 && h[1] > 0 && h[2] > 0))
          throw kiln::InvalidArgument(fmt::format("--spacing '{}': expected DX,DY,DZ > 0", renderSpacing));
        render.spacing = h;
      }
      if (!renderImageSize.empty() && std::sscanf(renderImageSize.c_str(), "%dx%d", &render.width, &render.height) != 2)
        throw kiln::InvalidArgument(fmt::format("--size '{}': expected WxH", renderImageSize));
      if (renderOrder == "C" || renderOrder == "c") render.order = kiln::formats::ArrayOrder::C;
      else if (renderOrder == "F" || renderOrder == "f") render.order = kiln::formats::ArrayOrder::Fortran;
      else throw kiln::InvalidArgument(fmt::format("--order '{}': expected C or F", renderOrder));
      kiln::jobs::SolverRenderSummary s;
      try {
        s = kiln::jobs::renderSolverOutput(render);
      } catch (const kiln::Error& e) {
        if (!mpi.active()) throw;
        // One rank's failure must not leave the others waiting in a collective.
        fmt::print(stderr, "kiln[rank {}]: {}\n", worldRank, e.what());
        mpi.abort(2);
      }
      if (worldRank != 0) return 0;
      fmt::print("rendered {} of {} ({} times, {} views, {}x{}x{} bricks) in {:.2f} s\n", render.variable, render.input,
                 s.times.size(), s.views.size(), s.bricks[0], s.bricks[1], s.bricks[2], s.seconds);
      if (!render.dumpRoot.empty()) fmt::print("dumps in {}: kiln finish {} --out IMAGES\n", render.dumpRoot.string(), render.dumpRoot.string());
      for (const auto& image : s.images) fmt::print("image {}\n", image.string());
      return 0;
    }
#endif
#if KILN_HAVE_EXPLORER
    const auto precisionOf = [](const std::string& name) {
      for (kiln::PixelPrecision p : {kiln::PixelPrecision::U8, kiln::PixelPrecision::U16, kiln::PixelPrecision::F16,
                                     kiln::PixelPrecision::F32})
        if (name == kiln::toString(p)) return p;
      throw kiln::InvalidArgument(fmt::format("--precision '{}': expected u8, u16, f16 or f32", name));
    };
    const auto shellPair = [](const std::string& text) {
      int i = 0, j = 0;
      if (std::sscanf(text.c_str(), "%d:%d", &i, &j) != 2)
        throw kiln::InvalidArgument(fmt::format("shells '{}': expected I:J", text));
      return std::pair{i, j};
    };
    if (buildCmd->parsed()) {
      exploreBuild.dumps = kiln::finish::parseDumpSpan(exploreDumps);
      exploreBuild.precision = precisionOf(explorePrecision);
      exploreBuild.log = progressLine;
      const kiln::explore::BuildSummary b = kiln::explore::buildExploration(exploreBuild);
      const kiln::formats::ExplorationReader r(exploreBuild.output);
      fmt::print("{}: {} dumps added ({} in the file), {} shells of {}x{}, {} bytes\n", exploreBuild.output.string(),
                 b.dumps, r.info().dumps.size(), r.info().layers(), r.info().width(), r.info().height(),
                 std::filesystem::file_size(exploreBuild.output));
      for (const std::string& f : b.failures) fmt::print(stderr, "kiln: skipped: {}\n", f);
      return b.failures.empty() ? 0 : 1;
    }
    if (infoCmd->parsed()) {
      const kiln::formats::ExplorationReader r(exploreFile);
      const kiln::formats::ExplorationInfo& i = r.info();
      fmt::print("{}: variable '{}', view '{}' ({}), {} shells ({}), {}x{} {} RGBA, dumps {}\n", exploreFile.string(),
                 i.variable, i.view.name, kiln::toString(i.view.camera.projection), i.layers(),
                 i.order == kiln::formats::LayerOrder::InsideOut ? "inside-out" : "outside-in", i.width(), i.height(),
                 kiln::toString(i.precision), fmt::join(i.dumps, ", "));
      fmt::print("shell radii: {}\n", fmt::join(i.view.shellRadii, ", "));
      return 0;
    }
    if (rangeCmd->parsed()) {
      const kiln::formats::ExplorationReader r(exploreFile);
      const auto [i, j] = shellPair(exploreShells);
      const auto [first, last] = kiln::explore::frontToBackRange(r.info(), i, j);
      kiln::RgbaImage image = kiln::explore::loadCompositor(r, r.dumpIndex(exploreDump)).composite(first, last);
      kiln::finish::finishOverBackground(r.info().view, image);
      kiln::formats::writeImage(exploreOut, image);
      fmt::print("{}: shells {}..{} of dump {}\n", exploreOut.string(), i, j, exploreDump);
      return 0;
    }
    if (serveCmd->parsed()) {
      std::signal(SIGINT, requestStop);
      std::signal(SIGTERM, requestStop);
      exploreServe.stop = &stopRequested;
      exploreServe.onListening = [](const std::string& url) {
        fmt::print("kiln explore: serving {} (Ctrl-C stops)\n", url);
        std::fflush(stdout);
      };
      kiln::explore::serve(exploreServe);
      return 0;
    }
    if (exportCmd->parsed()) {
      const kiln::formats::ExplorationReader r(exploreFile);
      kiln::explore::ExportOptions e;
      e.output = exploreOut;
      e.dumps = kiln::finish::parseDumpSpan(exploreDumps);
      for (const std::string& range : splitList(exploreRanges)) e.ranges.push_back(shellPair(range));
      e.movieExtension = exploreMovie;
      kiln::jobs::ProgressBar bar("export");
      e.progress = [&](std::size_t done, std::size_t total) { bar.update(done, total); };
      const kiln::explore::ExportSummary x = kiln::explore::exportSequences(r, e);
      bar.close();
      fmt::print("{}: {} ranges, {} images, {} movies\n", exploreOut.string(), x.ranges, x.images, x.movies);
      return 0;
    }
#endif
    if (accuracyCmd->parsed()) {
      accuracy.progress = progressLine;
      const kiln::jobs::AccuracyReport report = kiln::jobs::runAccuracySweep(accuracy);
      kiln::jobs::writeAccuracyReport(report, accuracyOut);
      fmt::print("{} points; {}/accuracy.csv and accuracy.md (plot: scripts/plot_accuracy.py)\n", report.points.size(),
                 accuracyOut.string());
      return 0;
    }
    if (slurmCmd->parsed()) {
      slurm.kiln = std::filesystem::canonical("/proc/self/exe");
      slurm.finishArguments = {std::filesystem::absolute(slurmRoot).string(), "--out",
                               std::filesystem::absolute(slurmOut).string(), "--format", slurmFormats, "-q"};
      if (!slurmDumps.empty()) {
        kiln::finish::parseDumpSpan(slurmDumps);  // fail now, not in every task
        slurm.finishArguments.insert(slurm.finishArguments.end(), {"--dumps", slurmDumps});
      }
      if (!slurmViews.empty()) slurm.finishArguments.insert(slurm.finishArguments.end(), {"--views", slurmViews});
      slurm.finishArguments.insert(slurm.finishArguments.end(), slurmExtra.begin(), slurmExtra.end());
      if (slurm.logFolder.empty()) slurm.logFolder = std::filesystem::absolute(slurmOut) / "logs";
      const std::string script = kiln::jobs::slurmScript(slurm);
      if (slurmScriptPath.empty()) {
        fmt::print("{}", script);
      } else {
        kiln::formats::writeFileAtomically(slurmScriptPath, std::as_bytes(std::span(script.data(), script.size())));
        std::filesystem::create_directories(slurm.logFolder);
        fmt::print("wrote {}: sbatch {} ({} array tasks x {} ranks; logs in {})\n", slurmScriptPath, slurmScriptPath,
                   slurm.arrayTasks, slurm.ranksPerTask, slurm.logFolder.string());
      }
      return 0;
    }
    if (planCmd->parsed()) {
      kiln::jobs::RunShape shape = planPaper ? kiln::jobs::srendPaperShape() : planShape;
      for (const std::string& v : planViews) {
        kiln::jobs::PlannedView pv;
        int n = std::sscanf(v.c_str(), "%dx%dx%d*%d", &pv.width, &pv.height, &pv.layers, &pv.count);
        if (n == 2 && v.find('*') != std::string::npos) n = std::sscanf(v.c_str(), "%dx%d*%d", &pv.width, &pv.height, &pv.count);
        if (n < 2 || pv.width < 1 || pv.height < 1 || pv.layers < 1 || pv.count < 1)
          throw kiln::InvalidArgument(fmt::format("--view '{}': expected WxH[xLAYERS][*COUNT]", v));
        if (planPaper && shape.views.size() == kiln::jobs::srendPaperShape().views.size()) shape.views.clear();
        shape.views.push_back(pv);
      }
      if (shape.views.empty()) shape.views.push_back({});
      const std::map<std::string, kiln::PixelPrecision> precisions{{"u8", kiln::PixelPrecision::U8},
          {"u16", kiln::PixelPrecision::U16}, {"f16", kiln::PixelPrecision::F16}, {"f32", kiln::PixelPrecision::F32}};
      if (!precisions.count(planPrecision))
        throw kiln::InvalidArgument(fmt::format("--precision '{}': expected u8, u16, f16 or f32", planPrecision));
      shape.precision = precisions.at(planPrecision);
      if (!planFinishRanks.empty()) {
        shape.finishRanks.clear();
        for (const std::string& r : splitList(planFinishRanks)) shape.finishRanks.push_back(std::stoi(r));
      }
      const kiln::jobs::MeasuredRates rates = kiln::jobs::measureRates(shape.precision);
      fmt::print("{}", kiln::jobs::formatPlan(shape, rates, kiln::jobs::planRun(shape, rates)));
      if (planPaper)
        fmt::print("paper (section 7): 36 GB per dump from 216 teams; 8 GB of incoming buffers + 2.2 GB target for 16 "
                   "shells at 4096x2048 RGBA; about 7 minutes on one thread per dump; 82 images\n");
      return 0;
    }
    if (dumpInfo->parsed()) return runDumpInfo(dumpFiles);
    if (dumpVerify->parsed()) return runDumpVerify(dumpFiles);
    if (compareCmd->parsed()) return runCompare(compareA, compareB, tolerance);
    if (app.got_subcommand("features")) {
      for (const kiln::jobs::Feature& f : kiln::jobs::builtFeatures())
        fmt::print("{:<15} {:<4} {}\n", f.name, f.built ? "yes" : "no", f.detail);
      return 0;
    }
    if (app.got_subcommand("renderers")) {
      for (const std::string& name : kiln::render::rendererNames()) fmt::print("{}\n", name);
      return 0;
    }
  } catch (const kiln::Error& e) {
    fmt::print(stderr, "kiln: {}\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "kiln: internal error: {}\n", e.what());
    return 3;
  }
  return 0;
}
