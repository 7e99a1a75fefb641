// SPDX-License-Identifier: Apache-2.0
// Range compositing of shells (issue 9): time to composite a range of 32
// shells at 4096x2048 on one core from the disjoint sparse table (goal:
// under 50 ms), as a ratio against compositing the range's layers directly
// in the same process; the table's build time and memory; and exploration
// file bytes per dump at each precision.
// Every time is the best of three runs of that range.
// Run: build/bench/bench_explore [--size WxH] [--shells N]   (default 4096x2048, 32; ~15 GB of memory)
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>

#include <fmt/format.h>
#include <unistd.h>

#include "kiln/explore/range_compositor.h"
#include "kiln/finish/composite.h"
#include "kiln/formats/exploration_file.h"

namespace {

using namespace kiln;
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// A shell of a star: soft cells of colour with alpha, different per shell.
RgbaImage shellLayer(int w, int h, int shell) {
  RgbaImage image(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double lon = 2 * M_PI * (x + 0.5) / w, lat = M_PI * (y + 0.5) / h;
      const double cell = 0.5 + 0.5 * std::sin(6 * lon + shell) * std::sin(5 * lat - 0.3 * shell);
      const float a = static_cast<float>(0.02 + 0.12 * cell * cell);
      image.at(x, y) = {a * 0.9f, a * static_cast<float>(0.3 + 0.02 * shell), a * 0.1f, a};
    }
  return image;
}

}  // namespace

int main(int argc, char** argv) {
  int width = 4096, height = 2048, shells = 32;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], "--size") == 0) std::sscanf(argv[i + 1], "%dx%d", &width, &height);
    if (std::strcmp(argv[i], "--shells") == 0) shells = std::atoi(argv[i + 1]);
  }
  omp_set_num_threads(1);  // per-core figures
  std::vector<RgbaImage> layers;
  for (int s = 0; s < shells; ++s) layers.push_back(shellLayer(width, height, s));
  auto t0 = Clock::now();
  const explore::RangeCompositor table(layers);
  const double build = since(t0);
  fmt::print("range compositing, {} shells at {}x{}, one core\n", shells, width, height);
  fmt::print("  table: built in {:.2f} s, {:.2f} GiB ({} images of 16-bit RGBA)\n", build,
             static_cast<double>(table.tableBytes()) / (1 << 30),
             table.tableBytes() / (static_cast<std::size_t>(width) * height * 8));

  // Ranges: the full span, a long and a short one, and random ones.
  std::mt19937 rng(1);
  std::vector<std::pair<int, int>> ranges{{0, shells - 1}, {1, shells - 2}, {3, 4}, {shells / 2 - 1, shells / 2}};
  std::uniform_int_distribution<int> pick(0, shells - 1);
  while (ranges.size() < 16) {
    int i = pick(rng), j = pick(rng);
    if (i > j) std::swap(i, j);
    ranges.push_back({i, j});
  }
  double tableWorst = 0, tableSum = 0, directSum = 0, directWorst = 0, bytesSum = 0;
  std::pair<int, int> worstRange;
  float worstError = 0;
  RgbaImage fast;  // reused between queries, as a server does
  table.composite(0, 1, fast);
  for (const auto& [i, j] : ranges) {
    // Best of three for each (this shared 2-core VM is noisy).
    double t = 1e30, b = 1e30, d = 1e30;
    RgbaImage direct(width, height);
    for (int repeat = 0; repeat < 3; ++repeat) {
      t0 = Clock::now();
      table.composite(i, j, fast);
      t = std::min(t, since(t0));
      t0 = Clock::now();
      const std::vector<std::uint8_t> bytes = table.compositeRgba8(i, j, {0, 0, 0, 1});
      b = std::min(b, since(t0));
      t0 = Clock::now();
      std::fill(direct.pixels.begin(), direct.pixels.end(), PremultipliedRgba{});
      for (int k = i; k <= j; ++k)
        finish::accumulateBehind(direct.pixels.data(), layers[k].pixels.data(), direct.pixels.size());
      d = std::min(d, since(t0));
    }
    bytesSum += b;
    tableSum += t, directSum += d;
    if (t > tableWorst) tableWorst = t, worstRange = {i, j};
    directWorst = std::max(directWorst, d);
    for (std::size_t p = 0; p < fast.pixels.size(); p += 97)
      worstError = std::max({worstError, std::abs(fast.pixels[p].r - direct.pixels[p].r),
                             std::abs(fast.pixels[p].a - direct.pixels[p].a)});
  }
  const double n = static_cast<double>(ranges.size());
  fmt::print("  sparse table: {:.1f} ms per range on average, {:.1f} ms worst (shells {}..{}; goal < 50 ms); 1 \"over\" "
             "per pixel\n", 1e3 * tableSum / n, 1e3 * tableWorst, worstRange.first, worstRange.second);
  fmt::print("  sparse table to 8-bit RGBA over the background (what the browser gets): {:.1f} ms per range\n",
             1e3 * bytesSum / n);
  fmt::print("  direct (baseline): {:.1f} ms per range on average, {:.1f} ms worst -> the table is {:.1f}x faster\n",
             1e3 * directSum / n, 1e3 * directWorst, directSum / tableSum);
  fmt::print("  largest difference from the direct float composite: {:.2e} (16-bit table)\n", worstError);

  // File bytes per dump (HDF5, shuffle + deflate), at a size that writes quickly.
  const int fw = std::min(width, 1024), fh = std::min(height, 512);
  std::vector<RgbaImage> small;
  for (int s = 0; s < shells; ++s) small.push_back(shellLayer(fw, fh, s));
  fmt::print("exploration file bytes per dump, {} shells at {}x{} (raw float RGBA {:.1f} MiB):\n", shells, fw, fh,
             static_cast<double>(fw) * fh * 16 * shells / (1 << 20));
  for (PixelPrecision p : {PixelPrecision::U8, PixelPrecision::U16, PixelPrecision::F16, PixelPrecision::F32}) {
    formats::ExplorationInfo info;
    info.view.name = "shells";
    info.view.camera.projection = Projection::LonLat;
    info.view.camera.eye = {0, 0, 0};
    info.view.camera.lookAt = {1, 0, 0};
    info.view.width = fw;
    info.view.height = fh;
    for (int s = 0; s <= shells; ++s) info.view.shellRadii.push_back(0.1 + 0.9 * s / shells);
    info.variable = "FV";
    info.precision = p;
    const auto path = std::filesystem::temp_directory_path() / fmt::format("kiln-bench-explore-{}.h5", ::getpid());
    formats::writeExploration(path, info, {{0, small}}, false);
    const auto one = std::filesystem::file_size(path);
    t0 = Clock::now();
    formats::writeExploration(path, info, {{1, small}}, true);
    const double append = since(t0);
    const auto two = std::filesystem::file_size(path);
    std::filesystem::remove(path);
    fmt::print("  {:>3}: {:7.2f} MiB per dump (appending one took {:.2f} s)\n", toString(p),
               static_cast<double>(two - one) / (1 << 20), append);
  }
  return 0;
}
