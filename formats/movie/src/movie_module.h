// SPDX-License-Identifier: Apache-2.0
// The interface between kiln::movie (movie.cpp, linked by kiln's programs)
// and kiln-movie-ffmpeg.so (ffmpeg_module.cpp), the module that links
// FFmpeg and is loaded on first use: FFmpeg and its codecs are some 120
// shared libraries that a `kiln finish` to PNG or a `kiln demo --no-movie`
// would otherwise load at every start. Both sides are built from this tree
// and installed together (libexec/kiln), so the table carries C++ types
// and exceptions; the interface number guards against a stale module.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "kiln/formats/movie.h"

// Bumped when the table below changes.
#define KILN_MOVIE_MODULE_ABI 1

namespace kiln::formats::detail {

struct MovieModule {
  void* (*open)(const std::filesystem::path& path, const MovieOptions& options);  // an encoder; throws
  void (*addFrame)(void* encoder, const RgbaImage& frame);
  void (*finish)(void* encoder);
  void (*destroy)(void* encoder);
  int (*frames)(const void* encoder);
  int (*width)(const void* encoder);
  int (*height)(const void* encoder);
  std::string (*codecName)(const void* encoder);
  DecodedMovie (*decode)(const std::filesystem::path& path);
  void (*concat)(const std::vector<std::filesystem::path>& segments, const std::filesystem::path& output);
  std::vector<std::string> (*codecs)();
  std::string (*version)();
};

// The number both sides compare: the table's version and the sizes of the
// types that cross it, so a layout change made without a bump is refused
// too (a module from another build tree is never called into).
constexpr int movieModuleInterface() {
  return KILN_MOVIE_MODULE_ABI * 100000 +
         static_cast<int>((sizeof(MovieOptions) * 7 + sizeof(RgbaImage) * 11 + sizeof(DecodedMovie) * 13 +
                           sizeof(MovieModule) * 17 + sizeof(std::filesystem::path) * 19 + sizeof(std::string) * 23) %
                          100000);
}

}  // namespace kiln::formats::detail

namespace kiln::formats::ffmpeg {

// What MovieEncoder does, in the module.
class FfmpegEncoder {
 public:
  FfmpegEncoder(std::filesystem::path path, MovieOptions options);
  ~FfmpegEncoder();
  FfmpegEncoder(const FfmpegEncoder&) = delete;
  FfmpegEncoder& operator=(const FfmpegEncoder&) = delete;
  void addFrame(const RgbaImage& frame);
  void finish();
  int frames() const;
  int width() const;
  int height() const;
  std::string codecName() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

DecodedMovie decodeMovie(const std::filesystem::path& path);
void concatMovies(const std::vector<std::filesystem::path>& segments, const std::filesystem::path& output);
std::vector<std::string> availableMovieCodecs();
std::string libraryVersion();

}  // namespace kiln::formats::ffmpeg
