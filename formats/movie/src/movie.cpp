// SPDX-License-Identifier: Apache-2.0
// MovieEncoder and friends, forwarded to kiln-movie-ffmpeg.so, loaded on
// first use (see movie_module.h).
#include "kiln/formats/movie.h"

#include <mutex>

#include "kiln/core/error.h"
#include "kiln/core/module_loader.h"
#include "movie_module.h"

namespace kiln::formats {
namespace {

const detail::MovieModule& module() {
  static const detail::MovieModule* m = nullptr;
  static std::string failure;
  static std::once_flag once;
  std::call_once(once, [] {
    void* h = loadKilnModule({KILN_MOVIE_MODULE_NAME, "KILN_MOVIE_MODULE", KILN_MOVIE_MODULE_BUILD_PATH,
                              "kiln_movie_abi", detail::movieModuleInterface()},
                             failure);
    if (!h) return;
    const auto table = reinterpret_cast<const detail::MovieModule* (*)()>(moduleSymbol(h, "kiln_movie_module"));
    if (table) m = table();
    else failure = "the movie module has no kiln_movie_module table";
  });
  if (!m) throw IoError("movies (FFmpeg): " + failure);
  return *m;
}

}  // namespace

struct MovieEncoder::State {
  const detail::MovieModule* module = nullptr;
  void* encoder = nullptr;
};

MovieEncoder::MovieEncoder(std::filesystem::path path, MovieOptions options) : state_(std::make_unique<State>()) {
  state_->module = &module();
  state_->encoder = state_->module->open(path, options);
}

MovieEncoder::~MovieEncoder() { state_->module->destroy(state_->encoder); }

void MovieEncoder::addFrame(const RgbaImage& frame) { state_->module->addFrame(state_->encoder, frame); }
void MovieEncoder::finish() { state_->module->finish(state_->encoder); }
int MovieEncoder::frames() const { return state_->module->frames(state_->encoder); }
int MovieEncoder::width() const { return state_->module->width(state_->encoder); }
int MovieEncoder::height() const { return state_->module->height(state_->encoder); }
std::string MovieEncoder::codecName() const { return state_->module->codecName(state_->encoder); }

DecodedMovie decodeMovie(const std::filesystem::path& path) { return module().decode(path); }

void concatMovies(const std::vector<std::filesystem::path>& segments, const std::filesystem::path& output) {
  module().concat(segments, output);
}

std::vector<std::string> availableMovieCodecs() { return module().codecs(); }

std::string movieLibraryVersion() {
  try {
    return module().version();
  } catch (const IoError& e) {
    return e.what();
  }
}

}  // namespace kiln::formats
