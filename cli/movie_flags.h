// SPDX-License-Identifier: Apache-2.0
// The movie options `kiln movie` and `kiln finish --movie` share.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "kiln/formats/movie.h"
#include "kiln/pipelines/movie_job.h"

namespace kiln::cli {

struct MovieFlags {
  std::string output, views, poster, missing = "error", chroma = "420", fit, background = "0,0,0", codec,
              preset = "medium", bitRate;
  int fps = 30, crf = -1, columns = 0, threads = 0;
  bool lossless = false;
};

void addMovieFlags(CLI::App* command, MovieFlags& flags);
formats::MovieOptions movieOptions(const MovieFlags& flags);
void printMovieSummary(const pipelines::MovieSummary& summary, const std::string& path);

}  // namespace kiln::cli
