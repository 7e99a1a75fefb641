// SPDX-License-Identifier: Apache-2.0
// `kiln movie`: finished frames to a movie, from an image folder or straight
// from a finish run (frames composited in memory, never written as files).
// Several views tile into one frame (two side by side: a stereo pair).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "kiln/core/partial_plane.h"
#include "kiln/formats/movie.h"

namespace kiln::pipelines {

enum class MissingFrames { Error, Skip, Hold };

// Parses "error", "skip" or "hold"; throws InvalidArgument otherwise.
MissingFrames parseMissingFrames(const std::string& text);

struct MovieSummary {
  int frames = 0;
  int held = 0;                        // frames that repeat an earlier one
  std::vector<std::string> missing;    // "view star dump 000007", in dump order
  std::vector<std::uint64_t> skipped;  // dump steps with no frame in the movie
  int width = 0, height = 0;
  std::string codec;
  std::uint64_t bytes = 0;
  double seconds = 0;                  // wall time spent encoding
  double durationSeconds = 0;          // of the movie
};

// Turns dump steps (the images of some or all views) into movie frames.
class MovieAssembler {
 public:
  // views: tiled left to right, top to bottom, `columns` per row (0: one row).
  MovieAssembler(std::filesystem::path output, std::vector<std::string> views, int columns, MissingFrames policy,
                 formats::MovieOptions options, std::filesystem::path poster = {},
                 std::function<void(const std::string&)> progress = {});
  ~MovieAssembler();

  // The images of one step, by view name; missing views follow the policy.
  void addStep(std::uint64_t dump, const std::map<std::string, const RgbaImage*>& images);
  // Publishes the movie (and poster). With MissingFrames::Error and a missing
  // frame, or with no frame at all, throws and leaves no movie behind.
  MovieSummary finish();

 private:
  RgbaImage tile(const std::map<std::string, const RgbaImage*>& images, std::uint64_t dump);

  std::filesystem::path output_, poster_;
  std::vector<std::string> views_;
  int columns_;
  MissingFrames policy_;
  formats::MovieOptions options_;
  std::function<void(const std::string&)> progress_;
  std::unique_ptr<formats::MovieEncoder> encoder_;
  std::map<std::string, RgbaImage> last_;  // per view, for MissingFrames::Hold
  MovieSummary summary_;
  bool posterWritten_ = false;
  double startSeconds_ = 0;
};

struct MovieFolderOptions {
  std::filesystem::path imageFolder;  // holds the views' images, named by `pattern`
  std::string pattern;                // the views' output pattern (kiln/core/output_names.h); empty: the default
  std::vector<std::string> views;     // empty: the folder's only view
  int columns = 0;
  std::optional<std::uint64_t> firstDump, lastDump;
  MissingFrames missing = MissingFrames::Error;
  std::filesystem::path output, poster;
  formats::MovieOptions movie;
  std::function<void(const std::string&)> progress;
};

// With MissingFrames::Error every missing frame is listed before anything is encoded.
MovieSummary makeMovieFromFolder(const MovieFolderOptions& options);

}  // namespace kiln::pipelines
