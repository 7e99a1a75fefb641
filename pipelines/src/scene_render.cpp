// SPDX-License-Identifier: Apache-2.0
#include "kiln/pipelines/scene_render.h"

#include <algorithm>
#include <chrono>
#include <fstream>

#include <fmt/format.h>

#include "kiln/core/error.h"
#include "kiln/finish/step_check.h"
#include "kiln/formats/dump_writer.h"
#include "kiln/formats/image_io.h"
#include "kiln/insitu/session.h"
#include "kiln/render/renderer.h"
#include "kiln/scenes/decomposition.h"
#include "kiln/scenes/reference_scene.h"

namespace kiln::pipelines {

using namespace kiln::scenes;

SceneRenderSummary renderScene(const SceneRenderOptions& o) {
  ReferenceScene scene = loadReferenceScene(o.scene, o.opacityScale);
  scene.view.integration = o.integration;
  scene.view.maxError = o.maxError;
  if (o.stepCells > 0) scene.view.step = o.stepCells * scene.grid.cellSize[0];
  const int n = scene.cellsPerSide;
  const std::size_t cells = static_cast<std::size_t>(n) * n * n;
  // The volume: analytic, or a raw little-endian file in the scene's layout ([z][y][x], x fastest).
  std::vector<float> volume;
  std::vector<std::uint8_t> bytes;
  ScalarField field;
  if (o.volume == "ml" || o.volume == "star") {
    field = referenceField(o.volume);
  } else {
    std::ifstream raw(o.volume, std::ios::binary | std::ios::ate);
    if (!raw) throw IoError(fmt::format("{}: cannot open volume", o.volume));
    const std::size_t element = scene.dtype == "uint8" ? 1 : 4;
    const auto size = static_cast<std::size_t>(raw.tellg());
    if (size != cells * element)
      throw InvalidArgument(fmt::format("{}: {} bytes; the scene's {}^3 {} volume needs {}", o.volume, size, n, scene.dtype,
                                        cells * element));
    raw.seekg(0);
    if (element == 1) {
      bytes.resize(cells);
      raw.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(cells));
    } else {
      volume.resize(cells);
      raw.read(reinterpret_cast<char*>(volume.data()), static_cast<std::streamsize>(cells * 4));
    }
    if (!raw) throw IoError(fmt::format("{}: read failed", o.volume));
  }
  // Cell value at (i, j, k), clamped to the volume (ghosts repeat the edge).
  const auto at = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    i = std::clamp<std::int64_t>(i, 0, n - 1), j = std::clamp<std::int64_t>(j, 0, n - 1), k = std::clamp<std::int64_t>(k, 0, n - 1);
    const std::size_t index = static_cast<std::size_t>(i + n * (j + static_cast<std::int64_t>(n) * k));
    return bytes.empty() ? volume[index] : static_cast<float>(bytes[index]);
  };

  const auto extents = decompose({evenCuts(n, o.bricks[0]), evenCuts(n, o.bricks[1]), evenCuts(n, o.bricks[2])});
  const render::ColorTable table = render::bakeColorTable(scene.transfer);
  struct Held {
    std::vector<float> floats;
    std::vector<std::uint8_t> bytes;
    render::Brick brick;
  };
  std::vector<Held> bricks(extents.size());
  for (std::size_t b = 0; b < extents.size(); ++b) {
    Held& h = bricks[b];
    const BrickExtent& e = extents[b];
    if (field) {
      h.floats = sampleCells(field, scene.grid, e, 1);
    } else {
      const std::int64_t nx = e.size[0] + 2, ny = e.size[1] + 2, nz = e.size[2] + 2;
      for (std::int64_t k = 0; k < nz; ++k)
        for (std::int64_t j = 0; j < ny; ++j)
          for (std::int64_t i = 0; i < nx; ++i) {
            const float v = at(e.origin[0] + i - 1, e.origin[1] + j - 1, e.origin[2] + k - 1);
            if (bytes.empty()) h.floats.push_back(v);
            else h.bytes.push_back(static_cast<std::uint8_t>(v));
          }
    }
    h.brick.id = static_cast<std::uint32_t>(b);
    if (h.bytes.empty()) h.brick.cells = render::Float32Cells{h.floats.data(), 0.0f, 1.0f, &scene.transfer};
    else h.brick.cells = render::ScaledByteCells{h.bytes.data(), &table};
    h.brick.size = e.size;
    h.brick.ghostWidth = 1;
    h.brick.cellOrigin = e.origin;
    h.brick.grid = scene.grid;
  }

  const auto renderer = render::createRenderer(scene.view.renderer);
  SceneRenderSummary s;
  s.nominalSamples = nominalSamples(scene.view, {scene.grid.origin, scene.grid.origin + static_cast<double>(n) * scene.grid.cellSize});
  std::vector<PartialPlane> partials;
  s.bestSeconds = 1e300;
  for (int run = 0; run < std::max(1, o.repeat); ++run) {
    partials.clear();
    render::RenderStats stats;
    const auto t0 = std::chrono::steady_clock::now();
    for (const Held& h : bricks) partials.push_back(renderer->render(h.brick, scene.view, 0, {o.threads, &stats}));
    s.bestSeconds = std::min(s.bestSeconds, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    s.samplesTaken = stats.samplesTaken;
    ++s.runs;
  }
  // Dumps as solver ranks write them: a session per brick, written in the background.
  if (!o.dumpRoot.empty())
    for (std::size_t b = 0; b < bricks.size(); ++b) {
      formats::DumpWriterOptions writer;
      writer.root = o.dumpRoot;
      writer.writerIndex = static_cast<std::uint32_t>(b);
      writer.writerCount = static_cast<std::uint32_t>(bricks.size());
      writer.encode = o.encode;
      insitu::Session session(std::make_unique<formats::DumpWriter>(writer), {.threads = o.threads});
      session.beginDump(0);
      session.render(scene.view, bricks[b].brick);
      for (const formats::WriteStatus& status : {session.endDump(), session.close()})
        if (!status.ok()) throw IoError(status.error);
    }
  if (!o.image.empty()) formats::writeImage(o.image, finish::finishView(scene.view, partials));
  return s;
}

}  // namespace kiln::pipelines
