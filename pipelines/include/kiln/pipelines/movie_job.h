// SPDX-License-Identifier: Apache-2.0
// `kiln movie`: finished frames to a movie, from an image folder or straight
// from a finish run (frames composited in memory, never written as files).
// Several views tile into one frame (two side by side: a stereo pair); views
// of different sizes are each fitted into a cell of the largest's size.
// Frames follow the solver's cadence: the dumps that exist, every N-th dump
// number (N from the dumps, their common spacing, or given).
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

// A frame's view that has no image.
struct MissingFrame {
  std::string view;
  std::uint64_t dump = 0;
};

// "view star: dumps 000040, 000060 and 3 more; view top: dump 000080": each
// view once, at most `shown` dump numbers each.
std::string describeMissing(const std::vector<MissingFrame>& missing, std::size_t shown = 8);

// The common spacing of the dump numbers (their differences' greatest
// common divisor); 1 for fewer than two.
std::uint64_t dumpCadence(const std::vector<std::uint64_t>& sortedDumps);

struct MovieSummary {
  int frames = 0;
  int held = 0;                        // frames that repeat an earlier one
  std::vector<MissingFrame> missing;   // in dump order
  std::vector<std::uint64_t> skipped;  // dump steps with no frame in the movie
  std::uint64_t cadence = 1;           // dump numbers between frames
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
  // A frame every `every` dump numbers from the first; 0: the images' own
  // cadence. Gaps in it are the missing frames.
  std::uint64_t every = 0;
  MissingFrames missing = MissingFrames::Error;
  std::filesystem::path output, poster;
  formats::MovieOptions movie;
  std::function<void(const std::string&)> progress;
};

// With MissingFrames::Error the missing frames are reported (once, each
// view summarized) before anything is encoded.
MovieSummary makeMovieFromFolder(const MovieFolderOptions& options);

}  // namespace kiln::pipelines
