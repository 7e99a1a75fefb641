// SPDX-License-Identifier: Apache-2.0
// Movie encode speed: frames per second for 1024x512 and 1920x1080 frames,
// encoder threads on (automatic), for each codec kiln drives, printed with the
// ratio to libx264 at preset ultrafast measured in the same process.
// Run: build/bench/bench_movie [--frames N]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <fmt/format.h>
#include <unistd.h>

#include "kiln/formats/movie.h"

namespace {

using namespace kiln;

// A moving, smooth, colourful field: closer to a rendered volume than noise.
RgbaImage frameAt(int n, int w, int h) {
  RgbaImage img(w, h);
  const float t = 0.05f * static_cast<float>(n);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float u = static_cast<float>(x) / w - 0.5f, v = static_cast<float>(y) / h - 0.5f;
      const float r = std::sqrt(u * u + v * v);
      const float a = std::clamp(1.2f - 2.0f * r, 0.0f, 1.0f);
      const float s = 0.5f + 0.5f * std::sin(40.0f * r - 3.0f * t + 6.0f * std::atan2(v, u));
      img.at(x, y) = {a * (0.9f * s + 0.1f), a * 0.5f * s, a * 0.2f * (1 - s), a};
    }
  return img;
}

double encodeSeconds(const std::string& file, formats::MovieOptions o, const std::vector<RgbaImage>& frames) {
  const auto t0 = std::chrono::steady_clock::now();
  formats::MovieEncoder e(file, o);
  for (const RgbaImage& f : frames) e.addFrame(f);
  e.finish();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  int count = 30;
  for (int i = 1; i + 1 < argc; i += 2)
    if (std::string(argv[i]) == "--frames") count = std::max(2, std::atoi(argv[i + 1]));
  const auto dir = std::filesystem::temp_directory_path() / fmt::format("kiln-bench-movie-{}", ::getpid());
  std::filesystem::create_directories(dir);
  struct Codec {
    const char* label;
    const char* codec;
    const char* ext;
    const char* preset;
    bool lossless;
  };
  const Codec codecs[] = {{"libx264 ultrafast (baseline)", "libx264", "mp4", "ultrafast", false},
                          {"libx264 medium", "libx264", "mp4", "medium", false},
                          {"libx265 fast", "libx265", "mp4", "fast", false},
                          {"libvpx-vp9 realtime", "libvpx-vp9", "webm", "ultrafast", false},
                          {"libvpx-vp9 good (cpu-used 3)", "libvpx-vp9", "webm", "medium", false},
                          {"libsvtav1 preset 10", "libsvtav1", "webm", "fast", false},
                          {"ffv1 lossless", "ffv1", "mkv", "medium", true}};
  const auto available = formats::availableMovieCodecs();
  std::printf("| frame | codec | frames/s | x baseline |\n|---|---|---:|---:|\n");
  for (auto [w, h] : {std::pair{1024, 512}, std::pair{1920, 1080}}) {
    std::vector<RgbaImage> frames;
    for (int n = 0; n < count; ++n) frames.push_back(frameAt(n, w, h));
    double baseline = 0;
    for (const Codec& c : codecs) {
      if (std::find(available.begin(), available.end(), c.codec) == available.end()) continue;
      formats::MovieOptions o;
      o.codec = c.codec;
      o.preset = c.preset;
      o.lossless = c.lossless;
      const double s = encodeSeconds((dir / fmt::format("{}x{}.{}", w, h, c.ext)).string(), o, frames);
      const double fps = count / s;
      if (baseline == 0) baseline = fps;
      std::printf("| %dx%d | %s | %.1f | %.2f |\n", w, h, c.label, fps, fps / baseline);
    }
  }
  std::filesystem::remove_all(dir);
  return 0;
}
