// SPDX-License-Identifier: Apache-2.0
// kiln explore build | info | range | serve | export: shell exploration files.
#include <atomic>
#include <csignal>
#include <cstdio>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cli_support.h"
#include "kiln/core/error.h"
#include "kiln/explore/exploration.h"
#include "kiln/explore/server.h"
#include "kiln/finish/composite.h"
#include "kiln/formats/image_io.h"
#include "kiln/jobs/progress.h"

namespace {

std::atomic<bool> stopRequested{false};
extern "C" void requestStop(int) { stopRequested = true; }

}  // namespace

int main(int argc, char** argv) {
  using namespace kiln;
  CLI::App app{"Shell exploration files: build, range composites, browser explorer", "kiln explore"};
  app.require_subcommand(1);
  explore::BuildOptions build;
  std::string dumps, precision = "f16", shells, ranges, movieExtension;
  std::uint64_t dump = 0;
  std::filesystem::path file, out;
  explore::ServeOptions serve;
  auto* buildCmd = app.add_subcommand("build", "Write every shell of a view for a span of dumps into an HDF5 file");
  buildCmd->add_option("DUMPDIR", build.dumpRoot, "Dump folder")->required();
  buildCmd->add_option("--view", build.view, "The shell view's name")->required();
  buildCmd->add_option("-o,--output", build.output, "Exploration file (.h5)")->required();
  buildCmd->add_option("--dumps", dumps, "Dump numbers A:B[:STEP]");
  buildCmd->add_option("--variable", build.variable, "What the shells show (default: the view name)");
  buildCmd->add_option("--precision", precision, "Stored layers: u8, u16, f16, f32")->capture_default_str();
  buildCmd->add_flag("--append", build.append, "Add the dumps to an existing file");
  auto* infoCmd = app.add_subcommand("info", "What an exploration file holds");
  infoCmd->add_option("FILE", file, "Exploration file")->required();
  auto* rangeCmd = app.add_subcommand("range", "Composite shells I..J of one dump into an image");
  rangeCmd->add_option("FILE", file, "Exploration file")->required();
  rangeCmd->add_option("--dump", dump, "Dump number")->required();
  rangeCmd->add_option("--shells", shells, "I:J (0 innermost, inclusive)")->required();
  rangeCmd->add_option("--out", out, "Image (.png, .ppm, .exr)")->required();
  auto* serveCmd = app.add_subcommand("serve", "Serve the browser explorer (and a live gallery) on localhost");
  serveCmd->add_option("FILE", serve.files, "Exploration files: one, or two variables side by side");
  serveCmd->add_option("--gallery", serve.gallery, "A finish output folder: show its newest image per view");
  serveCmd->add_option("--port", serve.port, "Port (0: any free one)")->capture_default_str();
  serveCmd->add_option("--host", serve.host, "Address to listen on")->capture_default_str();
  serveCmd->add_option("--max-width", serve.maxWidth, "Reduce wider layers for the browser")->capture_default_str();
  auto* exportCmd = app.add_subcommand("export", "Write shell ranges as PNG images (and movies) for plain viewers");
  exportCmd->add_option("FILE", file, "Exploration file")->required();
  exportCmd->add_option("--out", out, "Folder")->required();
  exportCmd->add_option("--ranges", ranges, "I:J,I:J,... (default: every contiguous range)");
  exportCmd->add_option("--dumps", dumps, "Dump numbers A:B[:STEP]");
  exportCmd->add_option("--movie", movieExtension, "Also one movie per range over the dumps: mp4, webm or mkv");
  if (const std::optional<int> status = cli::parseCommandLine(app, argc, argv)) return *status;

  return cli::runCommand("explore", [&]() -> int {
    if (buildCmd->parsed()) {
      build.dumps = finish::parseDumpSpan(dumps);
      build.precision = cli::parsePrecision(precision);
      build.log = cli::progressLine;
      const explore::BuildSummary b = explore::buildExploration(build);
      const formats::ExplorationReader r(build.output);
      fmt::print("{}: {} dumps added ({} in the file), {} shells of {}x{}, {} bytes\n", build.output.string(), b.dumps,
                 r.info().dumps.size(), r.info().layers(), r.info().width(), r.info().height(),
                 std::filesystem::file_size(build.output));
      for (const std::string& f : b.failures) fmt::print(stderr, "kiln: skipped: {}\n", f);
      return b.failures.empty() ? 0 : 1;
    }
    if (infoCmd->parsed()) {
      const formats::ExplorationReader r(file);
      const formats::ExplorationInfo& i = r.info();
      fmt::print("{}: variable '{}', view '{}' ({}), {} shells ({}), {}x{} {} RGBA, dumps {}\n", file.string(), i.variable,
                 i.view.name, toString(i.view.camera.projection), i.layers(),
                 i.order == formats::LayerOrder::InsideOut ? "inside-out" : "outside-in", i.width(), i.height(),
                 toString(i.precision), fmt::join(i.dumps, ", "));
      fmt::print("shell radii: {}\n", fmt::join(i.view.shellRadii, ", "));
      return 0;
    }
    if (rangeCmd->parsed()) {
      const formats::ExplorationReader r(file);
      const auto [i, j] = cli::parseIntPair(shells, "--shells");
      const auto [first, last] = explore::frontToBackRange(r.info(), i, j);
      RgbaImage image = explore::loadCompositor(r, r.dumpIndex(dump)).composite(first, last);
      finish::finishOverBackground(r.info().view, image);
      formats::writeImage(out, image);
      fmt::print("{}: shells {}..{} of dump {}\n", out.string(), i, j, dump);
      return 0;
    }
    if (serveCmd->parsed()) {
      std::signal(SIGINT, requestStop);
      std::signal(SIGTERM, requestStop);
      serve.stop = &stopRequested;
      serve.onListening = [](const std::string& url) {
        fmt::print("kiln explore: serving {} (Ctrl-C stops)\n", url);
        std::fflush(stdout);
      };
      explore::serve(serve);
      return 0;
    }
    const formats::ExplorationReader r(file);
    explore::ExportOptions e;
    e.output = out;
    e.dumps = finish::parseDumpSpan(dumps);
    for (const std::string& range : cli::splitList(ranges)) e.ranges.push_back(cli::parseIntPair(range, "--ranges"));
    e.movieExtension = movieExtension;
    jobs::ProgressBar bar("export");
    e.progress = [&](std::size_t done, std::size_t total) { bar.update(done, total); };
    const explore::ExportSummary x = explore::exportSequences(r, e);
    bar.close();
    fmt::print("{}: {} ranges, {} images, {} movies\n", out.string(), x.ranges, x.images, x.movies);
    return 0;
  });
}
