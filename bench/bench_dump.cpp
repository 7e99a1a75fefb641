// SPDX-License-Identifier: Apache-2.0
// What dumps cost: the reference scene (../shared/bench/scene.json) split into
// 4x4x4 bricks, one dump file per brick as 64 ranks would write them.
//  1. bytes on disk per precision and compression (none, LZ4, zstd), against
//     raw 8-bit RGBA of the same screen rectangles (what a naive writer stores);
//  2. encode throughput of the writer, and decode throughput of a finish
//     reading the same files (one thread);
//  3. the solver-visible time of render + hand-over to the background writer
//     against render alone, measured in the same process, for 1, 8 and 64
//     bricks (one dump file each, durable: fsync'ed) and for teams of 8
//     (members encode, one file per team): how the cost grows with the
//     number of files each core writes per frame.
// Run: build/bench/bench_dump [--scene PATH] [--volume star|ml] [--opacity-scale S] [--repeat R] [--split N]
//      [--handover-splits 1,2,4]   (N^3 bricks for the tables; each hand-over split S gives S^3 bricks)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <omp.h>

#include <fmt/format.h>

#include "kiln/formats/dump.h"
#include "kiln/formats/dump_writer.h"
#include "kiln/scenes/reference_scene.h"
#include "kiln/render/renderer.h"

namespace {

using namespace kiln;
using Clock = std::chrono::steady_clock;

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

}  // namespace

std::vector<scenes::SampledBrick> sampleBricks(const scenes::ReferenceScene& scene, const std::string& volume, int split) {
  const int n = scene.cellsPerSide;
  const auto extents = scenes::decompose({scenes::evenCuts(n, split), scenes::evenCuts(n, split), scenes::evenCuts(n, split)});
  std::vector<scenes::SampledBrick> bricks;
  for (std::size_t b = 0; b < extents.size(); ++b)
    bricks.push_back(scenes::sampleBrick(scenes::referenceField(volume), scene.grid, extents[b], 1,
                                         static_cast<std::uint32_t>(b), scene.transfer));
  return bricks;
}

std::vector<std::unique_ptr<formats::DumpWriter>> makeWriters(const std::filesystem::path& root, std::size_t count) {
  std::vector<std::unique_ptr<formats::DumpWriter>> writers;
  for (std::size_t w = 0; w < count; ++w) {
    formats::DumpWriterOptions o;
    o.root = root;
    o.writerIndex = static_cast<std::uint32_t>(w);
    o.writerCount = static_cast<std::uint32_t>(count);
    writers.push_back(std::make_unique<formats::DumpWriter>(o));
  }
  return writers;
}

// The best of `repeat` alternating runs of render alone and render + hand-over
// (the machine's drift hits both alike); each frame's files are flushed
// before the next frame.
template <class HandOver>
std::pair<double, double> bestAlternating(int repeat, const std::vector<scenes::SampledBrick>& bricks,
                                          const render::Renderer& renderer, const View& view, HandOver&& handOver,
                                          std::vector<std::unique_ptr<formats::DumpWriter>>& writers) {
  double alone = 1e30, with = 1e30;
  for (int r = 0; r < 2 * repeat; ++r) {
    auto t0 = Clock::now();
    for (const auto& b : bricks) {
      PartialPlane p = renderer.render(b.brick, view);
      if (p.pixels.data() == nullptr && !p.empty()) std::abort();
    }
    alone = std::min(alone, since(t0));
    t0 = Clock::now();
    handOver(static_cast<std::uint64_t>(r));
    with = std::min(with, since(t0));
    for (auto& w : writers) w->flush();
  }
  for (auto& w : writers) w->close();
  return {alone, with};
}

// 3 and 4. Solver-visible time per frame for one split of the scene: render
// alone against render + hand-over, one dump file per brick, and teams of 8
// (kiln's team writer: members encode their records in their own thread,
// the team's one writer publishes one file).
void handOver(const scenes::ReferenceScene& scene, const std::string& volume, int split, int repeat) {
  const std::vector<scenes::SampledBrick> bricks = sampleBricks(scene, volume, split);
  const auto renderer = render::createRenderer("raycast");
  View view = scene.view;
  view.precision = PixelPrecision::F16;
  const auto tmp = std::filesystem::temp_directory_path() / fmt::format("kiln-bench-dump-{}", ::getpid());

  auto writers = makeWriters(tmp / "files", bricks.size());
  const auto [renderOnly, renderAndSubmit] = bestAlternating(repeat, bricks, *renderer, view, [&](std::uint64_t dump) {
    for (std::size_t b = 0; b < bricks.size(); ++b) {
      formats::DumpContents c;
      c.header.dumpNumber = dump;
      c.views = {view};
      c.partials.push_back(renderer->render(bricks[b].brick, view));
      writers[b]->submit(std::move(c));
    }
  }, writers);
  double encode = 0, write = 0;
  for (auto& w : writers) encode += w->stats().encodeSeconds, write += w->stats().writeSeconds;

  constexpr std::size_t kTeam = 8;
  auto teamWriters = makeWriters(tmp / "teams", (bricks.size() + kTeam - 1) / kTeam);
  const auto [teamOnly, teamAndSubmit] = bestAlternating(repeat, bricks, *renderer, view, [&](std::uint64_t dump) {
    std::vector<std::vector<std::byte>> records;
    for (std::size_t b = 0; b < bricks.size(); ++b) {
      if (records.empty()) records.push_back(formats::encodeViewRecord(view));
      records.push_back(formats::encodePartialRecord(renderer->render(bricks[b].brick, view), view, {}));
      if ((b + 1) % kTeam == 0 || b + 1 == bricks.size())
        teamWriters[b / kTeam]->submitEncoded(dump, std::move(records)), records.clear();
    }
  }, teamWriters);
  std::filesystem::remove_all(tmp);

  const double files = static_cast<double>(bricks.size()) / omp_get_max_threads();
  std::printf("  %3zu bricks (%5.1f files per core per frame): render alone %.3f s; + hand-over, a file per brick %.3fx "
              "(goal <= 1.05x); teams of %zu, members encoding, %.3fx; writers: %.3f s encoding, %.3f s writing\n",
              bricks.size(), files, renderOnly, renderAndSubmit / renderOnly, kTeam, teamAndSubmit / teamOnly, encode, write);
}

int main(int argc, char** argv) {
  std::string scenePath = "../shared/bench/scene.json", volume = "star";
  double opacityScale = 1.0;
  int repeat = 5, split = 4;
  std::vector<int> handOverSplits{1, 2, 4};
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--scene") scenePath = argv[i + 1];
    else if (flag == "--volume") volume = argv[i + 1];
    else if (flag == "--opacity-scale") opacityScale = std::atof(argv[i + 1]);
    else if (flag == "--repeat") repeat = std::max(1, std::atoi(argv[i + 1]));
    else if (flag == "--split") split = std::max(1, std::atoi(argv[i + 1]));
    else if (flag == "--handover-splits") {
      handOverSplits.clear();
      for (const char* p = argv[i + 1]; *p;) {
        handOverSplits.push_back(std::max(1, std::atoi(p)));
        while (*p && *p != ',') ++p;
        if (*p == ',') ++p;
      }
    }
  }
  if (!std::filesystem::exists(scenePath)) {
    std::fprintf(stderr, "bench_dump: %s not found; run from the repository root or pass --scene PATH\n", scenePath.c_str());
    return 2;
  }
  const scenes::ReferenceScene scene = scenes::loadReferenceScene(scenePath, opacityScale);
  const int n = scene.cellsPerSide;
  const std::vector<scenes::SampledBrick> bricks = sampleBricks(scene, volume, split);
  const auto renderer = render::createRenderer("raycast");
  View view = scene.view;

  // Render once to get the partials the encoders work on.
  std::vector<PartialPlane> partials;
  for (const auto& b : bricks) partials.push_back(renderer->render(b.brick, view));
  std::uint64_t raw8 = 0, rawF32 = 0;
  for (const PartialPlane& p : partials) {
    raw8 += static_cast<std::uint64_t>(p.rect.area()) * 4;
    rawF32 += static_cast<std::uint64_t>(p.rect.area()) * 16;
  }
  std::printf("reference scene '%s', volume %s, %d^3 cells in %zu bricks, %dx%d, opacity x%g\n", scene.name.c_str(),
              volume.c_str(), n, bricks.size(), view.width, view.height, opacityScale);
  std::printf("raw 8-bit RGBA of the 64 screen rectangles: %llu bytes\n\n", static_cast<unsigned long long>(raw8));

  // 1 + 2. Bytes and encode throughput per precision.
  std::printf("| precision | compression | bytes (64 files) | / raw 8-bit RGBA | encode, M pixels/s | decode, M pixels/s |\n");
  std::printf("|---|---|---:|---:|---:|---:|\n");
  for (PixelPrecision precision : {PixelPrecision::U8, PixelPrecision::U16, PixelPrecision::F16, PixelPrecision::F32})
    for (const char* compression : {"none", "lz4", "zstd:1", "zstd:3"}) {
      view.precision = precision;
      const formats::EncodeOptions encode = formats::withCompression({}, compression);
      std::uint64_t bytes = 0;
      std::vector<std::vector<std::byte>> files(partials.size());
      // Each rank's step as the writer gets it (built outside the timing).
      std::vector<formats::DumpContents> steps(partials.size());
      for (std::size_t i = 0; i < partials.size(); ++i) steps[i].views = {view}, steps[i].partials = {partials[i]};
      double encodeBest = 1e30, decodeBest = 1e30;
      for (int r = 0; r < repeat; ++r) {
        bytes = 0;
        const auto t0 = Clock::now();
        for (std::size_t i = 0; i < partials.size(); ++i) {
          files[i] = formats::encodeDump(steps[i], encode);
          bytes += files[i].size();
        }
        encodeBest = std::min(encodeBest, since(t0));
        // As a finish reads: the index checked, then each partial into one buffer.
        PartialPlane decoded;
        const auto t1 = Clock::now();
        for (const std::vector<std::byte>& file : files) {
          const formats::DumpReader reader(file, "bench");
          reader.readPartialInto(reader.index().back(), decoded);
        }
        decodeBest = std::min(decodeBest, since(t1));
      }
      std::printf("| %s | %s | %llu | %.3f | %.0f | %.0f |\n", toString(precision), compression,
                  static_cast<unsigned long long>(bytes), static_cast<double>(bytes) / static_cast<double>(raw8),
                  static_cast<double>(rawF32 / 16) / encodeBest * 1e-6, static_cast<double>(rawF32 / 16) / decodeBest * 1e-6);
    }

  // 3 and 4. The hand-over, at several densities of dump files per core.
  std::printf("\nsolver-visible time per frame (best of %d alternating runs) on this machine's %d cores; each brick is a "
              "rank's, each file a durable write (fsync):\n", repeat, omp_get_max_threads());
  for (int s : handOverSplits) handOver(scene, volume, s, repeat);
  return 0;
}
