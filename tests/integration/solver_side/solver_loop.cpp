// SPDX-License-Identifier: Apache-2.0
// What a solver links: an in-situ session renders its brick and writes its
// dump in the background. Built against kiln::insitu only; the ctest beside
// it checks that the binary needs none of HDF5, netCDF, OpenImageIO, FFmpeg
// or MPI, and that the dump it writes is readable.
#include <cmath>
#include <cstdio>
#include <vector>

#include "kiln/formats/dump.h"
#include "kiln/formats/dump_writer.h"
#include "kiln/insitu/session.h"
#include "kiln/render/renderer.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: solver_loop DUMPDIR\n");
    return 2;
  }
  std::vector<std::uint8_t> cells(10 * 10 * 10, 128);
  kiln::render::ColorTable table{};
  table[128] = {1.0f, 0.5f, 0.25f, 0.2f};
  kiln::render::Brick brick;
  brick.cells = kiln::render::ScaledByteCells{cells.data(), &table};
  brick.size = {8, 8, 8};
  brick.ghostWidth = 1;
  brick.grid = {{-1, -1, -1}, {0.25, 0.25, 0.25}};
  kiln::View view;
  view.width = view.height = 32;
  view.step = 0.125;
  view.opacityUnitLength = 0.25;
  try {
    kiln::formats::DumpContents dump;
    dump.views = {view};
    dump.partials = {kiln::render::createRenderer("raycast")->render(brick, view, 0, {1})};
    kiln::formats::DumpWriterOptions writer;
    writer.root = argv[1];
    kiln::insitu::Session session(std::make_unique<kiln::formats::DumpWriter>(writer), {.threads = 1});
    session.beginDump(7);
    session.render(view, brick);
    for (const auto& status : {session.endDump(), session.close()})
      if (!status.ok()) throw std::runtime_error(status.error);
    const auto path = kiln::formats::dumpFilePath(argv[1], 7, 0);
    const auto back = kiln::formats::readDumpFile(path);
    // Half-float partials (the default) round-trip within 2^-11.
    bool same = back.views == dump.views && back.partials.size() == 1 &&
                back.partials[0].pixels.size() == dump.partials[0].pixels.size();
    const auto near = [](float a, float b) { return std::abs(a - b) <= 1.0f / 2048; };
    for (std::size_t i = 0; same && i < back.partials[0].pixels.size(); ++i) {
      const auto &p = back.partials[0].pixels[i], &q = dump.partials[0].pixels[i];
      same = near(p.r, q.r) && near(p.g, q.g) && near(p.b, q.b) && near(p.a, q.a);
    }
    std::printf("solver_loop: wrote %s (%s)\n", path.c_str(), same ? "verified" : "MISMATCH");
    return same ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "solver_loop: %s\n", e.what());
    return 1;
  }
}
