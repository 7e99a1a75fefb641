// SPDX-License-Identifier: Apache-2.0
// kiln movie IMAGEDIR -o OUT [--view V[,V2...]] ... | kiln movie concat SEGMENTS -o OUT
#include <filesystem>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli_support.h"
#include "kiln/core/error.h"
#include "kiln/finish/finish_options.h"
#include "movie_flags.h"

int main(int argc, char** argv) {
  using namespace kiln;
  CLI::App app{"Encode the images of a view (or tiled views) into webm/mp4/mkv", "kiln movie"};
  cli::MovieFlags movie;
  std::string folder, span, pattern;
  app.add_option("IMAGEDIR", folder, "Folder of finished images (names from the view's output pattern)");
  app.add_option("-o,--output", movie.output, "Movie file: .webm (VP9), .mp4 (H.264), .mkv (FFV1)");
  std::uint64_t every = 0;
  app.add_option("--span", span, "Dump numbers A:B or A:B:STEP (inclusive; STEP: a frame every STEP dump numbers)");
  app.add_option("--every", every, "A frame every N dump numbers (default: the images' own cadence)");
  app.add_option("--pattern", pattern, "The views' output pattern, if not the default {view}.{dump}");
  cli::addMovieFlags(&app, movie);
  std::vector<std::string> segments;
  std::string concatOutput;
  auto* concat = app.add_subcommand("concat", "Join segments in the given order without re-encoding");
  concat->add_option("SEGMENT", segments, "Movie segments, in dump order")->required();
  concat->add_option("-o,--output", concatOutput, "Joined movie")->required();
  if (const std::optional<int> status = cli::parseCommandLine(app, argc, argv)) return *status;

  return cli::runCommand("movie", [&] {
    if (concat->parsed()) {
      const std::vector<std::filesystem::path> paths(segments.begin(), segments.end());
      formats::concatMovies(paths, concatOutput);
      fmt::print("joined {} segments into {} ({} bytes)\n", segments.size(), concatOutput,
                 std::filesystem::file_size(concatOutput));
      return 0;
    }
    if (folder.empty() || movie.output.empty())
      throw InvalidArgument("kiln movie needs IMAGEDIR and -o OUT (or: kiln movie concat SEGMENTS -o OUT)");
    pipelines::MovieFolderOptions o;
    o.imageFolder = folder;
    o.views = cli::splitList(movie.views);
    o.columns = movie.columns;
    o.pattern = pattern;
    const finish::DumpSpan dumps = finish::parseDumpSpan(span);
    if (dumps.step != 1 && every != 0 && every != dumps.step)
      throw InvalidArgument(fmt::format("--span '{}' and --every {} disagree; give one", span, every));
    o.firstDump = dumps.first, o.lastDump = dumps.last;
    o.every = dumps.step != 1 ? dumps.step : every;
    o.missing = pipelines::parseMissingFrames(movie.missing);
    o.output = movie.output;
    o.poster = movie.poster;
    o.movie = cli::movieOptions(movie);
    o.progress = cli::progressLine;
    cli::printMovieSummary(pipelines::makeMovieFromFolder(o), movie.output);
    return 0;
  });
}
