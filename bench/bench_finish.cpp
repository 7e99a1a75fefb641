// SPDX-License-Identifier: Apache-2.0
// Finish-side figures (issue 8):
//  1. Compositing throughput, one core: float partial bytes composited per
//     second by kiln's "over" row kernel, as a ratio against a plain
//     per-pixel loop (the pre-streaming code) in the same process; and the
//     streaming path from dumps (decode included) in stored-precision bytes/s.
//  2. Peak memory (getrusage of a child process) finishing 8, 64 and 512
//     partials (2^3, 4^3, 8^3 bricks) into a 4096x2048 target: it must stay
//     near one target however many partials there are.
//  3. A scaled-down run of the paper's big configuration: 64 team files,
//     16 shells, RGBA lon/lat band + polar caps assembled into spheres.
// Run: build/bench/bench_finish [--quick]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>

#include <fmt/format.h>
#include <sys/resource.h>
#include <unistd.h>

#include "kiln/core/camera_rays.h"
#include "kiln/finish/composite.h"
#include "kiln/finish/finish_span.h"
#include "kiln/finish/visibility_order.h"
#include "kiln/formats/dump.h"
#include "kiln/scenes/star_run.h"

namespace {

using namespace kiln;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

View targetView(int width, int height) {
  View v;
  v.name = "target";
  v.camera.projection = Projection::Orthographic;
  v.camera.eye = {2.2, -3.1, 1.9};
  v.camera.lookAt = {0, 0, 0};
  v.camera.orthoHeight = 2.3;
  v.width = width;
  v.height = height;
  return v;
}

// One dump file per brick of an n^3 grid over [-1,1]^3, each partial a soft
// translucent colour wherever its rays cross the brick.
void writeGridDumps(const fs::path& root, int n, const View& view) {
  const CameraRays rays(view);
  for (int b = 0; b < n * n * n; ++b) {
    const int i = b % n, j = (b / n) % n, k = b / (n * n);
    PartialPlane p;
    p.brickId = static_cast<std::uint32_t>(b);
    p.brickBox = {{-1 + 2.0 * i / n, -1 + 2.0 * j / n, -1 + 2.0 * k / n},
                  {-1 + 2.0 * (i + 1) / n, -1 + 2.0 * (j + 1) / n, -1 + 2.0 * (k + 1) / n}};
    p.rect = rays.screenRect(p.brickBox);
    p.pixels.resize(static_cast<std::size_t>(p.rect.area()));
    for (int y = p.rect.y0; y < p.rect.y1; ++y)
      for (int x = p.rect.x0; x < p.rect.x1; ++x) {
        double t0, t1;
        if (!intersect(rays.throughPixel(x, y), p.brickBox, t0, t1) || t1 <= t0) continue;
        const float a = static_cast<float>(std::min(0.9, 0.6 * (t1 - t0) * n));
        p.at(x, y) = {a * (0.3f + 0.6f * i / n), a * (0.3f + 0.6f * j / n), a * (0.3f + 0.6f * k / n), a};
      }
    formats::DumpContents c;
    c.header = {0, static_cast<std::uint32_t>(b), static_cast<std::uint32_t>(n * n * n)};
    c.views = {view};
    c.partials = {std::move(p)};
    formats::writeDumpFile(formats::dumpFilePath(root, 0, static_cast<std::uint32_t>(b)), c);
  }
}

long maxRssKiB() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

// Child mode: finish one dump folder, print "rss_kib seconds pixel_bytes stored_bytes partials".
int runChild(const fs::path& root, int bandRows) {
  finish::FinishOptions o;
  o.bandRows = bandRows;
  o.overwrite = true;
  o.dumpRoot = root;
  o.outputFolder = root / "images";
  o.extensions = {"exr"};
  const long before = maxRssKiB();  // the process with its shared libraries, before any work
  const auto t0 = Clock::now();
  const finish::FinishSummary s = finish::finishSpan(o);
  const double t = seconds(t0);
  if (!s.ok()) {
    std::fprintf(stderr, "%s\n", s.failures.front().c_str());
    return 1;
  }
  std::printf("%ld %ld %.4f %llu %llu %llu\n", before, maxRssKiB(), t, static_cast<unsigned long long>(s.pixelBytes),
              static_cast<unsigned long long>(s.storedBytes), static_cast<unsigned long long>(s.partials));
  return 0;
}

struct ChildResult {
  long baseKiB = 0, rssKiB = 0;
  double seconds = 0;
  unsigned long long pixelBytes = 0, storedBytes = 0, partials = 0;
};

ChildResult finishInChild(const char* self, const fs::path& root, int bandRows = 0) {
  const std::string command = fmt::format("OMP_NUM_THREADS=1 '{}' --child '{}' {}", self, root.string(), bandRows);
  FILE* pipe = ::popen(command.c_str(), "r");
  ChildResult r;
  if (!pipe || std::fscanf(pipe, "%ld %ld %lf %llu %llu %llu", &r.baseKiB, &r.rssKiB, &r.seconds, &r.pixelBytes,
                           &r.storedBytes, &r.partials) != 6)
    std::fprintf(stderr, "bench_finish: the child failed\n");
  if (pipe) ::pclose(pipe);
  return r;
}

void compositingThroughput(bool quick) {
  // Partials in memory: 64 bricks' worth over a 2048x1024 target.
  const View view = targetView(2048, 1024);
  std::vector<PartialPlane> partials;
  for (int b = 0; b < 64; ++b) {
    PartialPlane p;
    p.brickId = static_cast<std::uint32_t>(b);
    p.rect = {(b % 8) * 200, (b / 8) * 100, (b % 8) * 200 + 640, (b / 8) * 100 + 320};
    p.brickBox = {{b * 1.0, 0, 0}, {b + 1.0, 1, 1}};
    p.pixels.assign(static_cast<std::size_t>(p.rect.area()), {0.1f, 0.05f, 0.02f, 0.2f});
    partials.push_back(std::move(p));
  }
  double bytes = 0;
  for (const PartialPlane& p : partials) bytes += static_cast<double>(p.rect.area()) * sizeof(PremultipliedRgba);
  const int repeats = quick ? 2 : 5;
  double kernel = 1e30, plain = 1e30;
  for (int r = 0; r < repeats; ++r) {
    RgbaImage target(view.width, view.height);
    auto t0 = Clock::now();
    for (const PartialPlane& p : partials)
      for (int y = p.rect.y0; y < p.rect.y1; ++y)
        finish::accumulateBehind(&target.at(p.rect.x0, y), &p.at(p.rect.x0, y), static_cast<std::size_t>(p.rect.width()));
    kernel = std::min(kernel, seconds(t0));
    RgbaImage baseline(view.width, view.height);
    t0 = Clock::now();
    for (const PartialPlane& p : partials)
      for (int y = p.rect.y0; y < p.rect.y1; ++y)
        for (int x = p.rect.x0; x < p.rect.x1; ++x) baseline.at(x, y) = over(baseline.at(x, y), p.at(x, y));
    plain = std::min(plain, seconds(t0));
  }
  fmt::print("compositing, one core, float partials in memory ({:.0f} MB of input):\n", bytes / 1e6);
  fmt::print("  kiln row kernel   {:8.0f} MB/s   ({:.2f}x the per-pixel loop; goal >= 1000 MB/s, paper ~86 MB/s)\n",
             bytes / kernel / 1e6, plain / kernel);
  fmt::print("  per-pixel loop    {:8.0f} MB/s   (baseline)\n", bytes / plain / 1e6);
}

void peakMemory(const char* self, bool quick) {
  const View view = quick ? targetView(1024, 512) : targetView(4096, 2048);
  const double targetMiB = static_cast<double>(view.width) * view.height * 16 / (1 << 20);
  fmt::print("\nfinishing from dumps into a {}x{} target ({:.0f} MiB float), one core, f16 partials, EXR out\n"
             "(peak RSS of a child process less its RSS before the finish, i.e. its shared libraries):\n",
             view.width, view.height, targetMiB);
  fmt::print("  {:>8} {:>14} {:>12} {:>12} {:>10} {:>12} {:>14}\n", "partials", "peak RSS - base", "decoded (f32)",
             "dump bytes", "seconds", "decoded MB/s", "stored MB/s");
  for (int n : {2, 4, 8}) {
    const fs::path root = fs::temp_directory_path() / fmt::format("kiln-bench-finish-{}-{}", ::getpid(), n);
    writeGridDumps(root, n, view);
    for (int bandRows : {0, view.height / 8}) {
      if (bandRows > 0 && n == 4) continue;
      const ChildResult r = finishInChild(self, root, bandRows);
      // What holding every decoded partial (float) at once would take.
      const double allMiB = static_cast<double>(r.pixelBytes) / 2 * 4 / (1 << 20);  // f16 bytes -> float bytes
      fmt::print("  {:>8} {:>11.0f} MiB {:>8.0f} MiB {:>8.0f} MiB {:>10.2f} {:>12.0f} {:>14.0f}{}\n", r.partials,
                 static_cast<double>(r.rssKiB - r.baseKiB) / 1024, allMiB, static_cast<double>(r.storedBytes) / (1 << 20),
                 r.seconds, static_cast<double>(r.pixelBytes) / r.seconds / 1e6,
                 static_cast<double>(r.storedBytes) / r.seconds / 1e6,
                 bandRows > 0 ? fmt::format("   (--band-rows {})", bandRows) : "");
    }
    std::error_code ec;
    fs::remove_all(root, ec);
  }
}

void bigConfiguration(const char* self, bool quick) {
  // The paper's shell views scaled down: a 64-team star (4^3 bricks, one team
  // file each) rendered from its centre in 16 shells, band + polar caps.
  const int side = quick ? 256 : 1024;
  std::vector<View> views;
  for (Projection p : {Projection::LonLat, Projection::NorthPole, Projection::SouthPole}) {
    View v;
    v.id = static_cast<std::uint32_t>(views.size());
    v.name = std::string("fv-") + (p == Projection::LonLat ? "band" : p == Projection::NorthPole ? "north" : "south");
    v.camera.projection = p;
    v.camera.eye = {0.013, -0.021, 0.017};
    v.camera.lookAt = {1, 0, 0};
    v.width = p == Projection::LonLat ? side : side / 4;  // caps: square, the band's resolution
    v.height = side / 4;
    v.step = 2.0 / 64 / 2;
    v.opacityUnitLength = 2.0 / 64;
    v.earlyTermination = 1;
    for (int s = 0; s <= 16; ++s) v.shellRadii.push_back(0.1 + 0.85 * s / 16);
    v.sphereClip.centre = v.camera.eye;
    views.push_back(v);
  }
  const fs::path root = fs::temp_directory_path() / fmt::format("kiln-bench-big-{}", ::getpid());
  const auto t0 = Clock::now();
  const scenes::AxisCuts cuts{scenes::evenCuts(64, 4), scenes::evenCuts(64, 4), scenes::evenCuts(64, 4)};
  scenes::renderStarStep(root, 0, 64, cuts, views, 0);
  const double render = seconds(t0);
  std::uintmax_t bytes = 0;
  for (const fs::path& f : formats::listDumpFiles(root, 0)) bytes += fs::file_size(f);
  const ChildResult r = finishInChild(self, root);
  std::error_code ec;
  std::size_t images = 0, spheres = 0;
  for (const auto& e : fs::directory_iterator(root / "images")) {
    ++images;
    spheres += e.path().filename().string().rfind("fv-sphere", 0) == 0;
  }
  if (std::getenv("KILN_BENCH_KEEP")) fmt::print("  kept {}\n", root.string());
  else fs::remove_all(root, ec);
  fmt::print("\nscaled-down Srend configuration: 64 team files, 16 shells, RGBA band {}x{} + caps {}x{} -> spheres {}x{}\n",
             side, side / 4, side / 4, side / 4, side, side / 2);
  fmt::print("  render {:.1f} s (both cores); dump {:.1f} MiB; finish (one core): {} partials, {} images in {:.2f} s, "
             "peak RSS {:.0f} MiB above the process's {:.0f} MiB of libraries; {} of the images are assembled spheres\n",
             render, static_cast<double>(bytes) / (1 << 20), r.partials, images, r.seconds,
             static_cast<double>(r.rssKiB - r.baseKiB) / 1024, static_cast<double>(r.baseKiB) / 1024, spheres);
}

// Ordering n^3 grid bricks for an eye inside: the free-cut partition, against
// the pairwise separating-plane graph it falls back to (O(n^2) pairs).
void orderingCost() {
  const auto grid = [](int n) {
    std::vector<Box3> boxes;
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
          boxes.push_back({{-1 + 2.0 * i / n, -1 + 2.0 * j / n, -1 + 2.0 * k / n},
                           {-1 + 2.0 * (i + 1) / n, -1 + 2.0 * (j + 1) / n, -1 + 2.0 * (k + 1) / n}});
    return boxes;
  };
  View view;
  view.camera.eye = {0.013, -0.21, 0.37};
  view.width = view.height = 8;
  fmt::print("\nvisibility order, eye inside the grid, one core:\n");
  for (int n : {16, 48}) {
    const std::vector<Box3> boxes = grid(n);
    const std::vector<PixelRect> rects(boxes.size(), PixelRect{0, 0, 8, 8});  // every pair overlaps on screen
    const auto t0 = Clock::now();
    const std::vector<std::size_t> order = finish::visibilityOrder(view, boxes, rects);
    fmt::print("  {:>7} bricks: free cuts {:.3f} s\n", order.size(), seconds(t0));
  }
  // The pairwise graph alone, on the 16^3 grid, by pairs tested.
  const std::vector<Box3> boxes = grid(16);
  const auto t0 = Clock::now();
  std::size_t ordered = 0;
  for (std::size_t i = 0; i < boxes.size(); ++i)
    for (std::size_t j = i + 1; j < boxes.size(); ++j) ordered += finish::occlusionBetween(view, boxes[i], boxes[j]) != 0;
  const double pairs = seconds(t0);
  fmt::print("     4096 bricks: the pairwise graph's {} pair tests ({} ordered) alone take {:.3f} s (grows as n^2: "
             "~{:.0f} s at 110,592)\n", boxes.size() * (boxes.size() - 1) / 2, ordered, pairs,
             pairs * std::pow(110592.0 / 4096.0, 2));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 4 && std::strcmp(argv[1], "--child") == 0) return runChild(argv[2], std::atoi(argv[3]));
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  compositingThroughput(quick);
  orderingCost();
  peakMemory(argv[0], quick);
  bigConfiguration(argv[0], quick);
  return 0;
}
