// SPDX-License-Identifier: Apache-2.0
// Movies through FFmpeg's libraries (libavcodec, libavformat, libswscale):
// encode finished frames to webm/mp4/mkv, decode them back (tests, checks),
// and join segments encoded in parallel without re-encoding.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "kiln/core/partial_plane.h"

namespace kiln::formats {

enum class ChromaFormat { Yuv420, Yuv444, Rgb };

struct MovieOptions {
  // Empty: the container's default (webm: libvpx-vp9, mp4: libx264, mkv: ffv1).
  std::string codec;
  int framesPerSecond = 30;
  int crf = -1;                 // constant quality; -1: the codec's default (vp9 32, x264 23, x265 28, av1 35)
  std::int64_t bitRate = 0;     // bits/s instead of crf, when > 0
  std::string preset = "medium";  // x264/x265 presets; mapped to cpu-used / preset for vp9 and av1
  int fitWidth = 0, fitHeight = 0;  // scale to fit within, keeping the aspect; 0: the frame size
  ChromaFormat chroma = ChromaFormat::Yuv420;  // 4:2:0 smears thin colormap lines; 4:4:4 or RGB keep them
  bool lossless = false;        // FFV1 in .mkv (RGB, bit-exact)
  PremultipliedRgba background{0, 0, 0, 1};  // frames are composited over it (opaque)
  int threads = 0;              // encoder threads; 0: automatic
};

// Encodes frames into a movie. The file is written under a temporary name
// and renamed into place by finish(); a failure or an unfinished encoder
// leaves nothing under the final name. Throws InvalidArgument (options,
// frame sizes) or IoError (the output), naming the movie.
class MovieEncoder {
 public:
  MovieEncoder(std::filesystem::path path, MovieOptions options);
  ~MovieEncoder();
  MovieEncoder(const MovieEncoder&) = delete;
  MovieEncoder& operator=(const MovieEncoder&) = delete;

  // Every frame must have the first frame's size.
  void addFrame(const RgbaImage& frame);
  // Flushes the encoder, writes the trailer, publishes the file.
  void finish();

  int frames() const;
  int width() const;   // encoded size (after fitting, even)
  int height() const;
  std::string codecName() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

struct DecodedMovie {
  int width = 0, height = 0;
  double framesPerSecond = 0;
  double durationSeconds = 0;
  std::string codec;
  std::vector<RgbaImage> frames;  // opaque RGB (alpha 1), in presentation order
};

// Decodes every frame (for tests and `kiln movie info`).
DecodedMovie decodeMovie(const std::filesystem::path& path);

// Joins segments of the same codec, size and rate in the given order,
// without re-encoding; timestamps continue across the seams.
void concatMovies(const std::vector<std::filesystem::path>& segments, const std::filesystem::path& output);

// The encoders this libavcodec has, among those kiln knows how to drive.
std::vector<std::string> availableMovieCodecs();

// "FFmpeg X (libavcodec A.B)", loading the movie module; or why it cannot
// be loaded (kiln features reports it).
std::string movieLibraryVersion();

}  // namespace kiln::formats
