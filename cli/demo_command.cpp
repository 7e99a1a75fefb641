// SPDX-License-Identifier: Apache-2.0
// kiln demo: the whole pipeline on the analytic star.
#include <algorithm>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli_support.h"
#include "kiln/pipelines/demo.h"
#include "kiln/scenes/decomposition.h"
#if KILN_HAVE_FFMPEG
#include "kiln/pipelines/movie_job.h"
#include "movie_flags.h"
#endif

int main(int argc, char** argv) {
  using namespace kiln;
  CLI::App app{"Render the analytic star split into bricks, dump, and finish images", "kiln demo"};
  pipelines::DemoOptions demo;
  std::string bricks = "2x2x2", imageSize = "512x512", formats = "png,ppm";
  app.add_option("--out", demo.outputFolder, "Output folder (dumps/ and images/ go inside)")->capture_default_str();
  app.add_option("--bricks", bricks, "Brick split NXxNYxNZ (uneven sizes allowed)")->capture_default_str();
  app.add_option("--grid", demo.gridCells, "Cells per side of the global grid")->capture_default_str();
  app.add_option("--image", imageSize, "Image size WxH")->capture_default_str();
  app.add_option("--dumps", demo.dumps, "Number of dump steps (the star evolves)")->capture_default_str();
  app.add_option("--threads", demo.threads, "Render threads per brick (0: the cores this process may use)")
      ->capture_default_str();
  app.add_option("--format", formats, "Image formats, comma-separated: png, ppm, exr")->capture_default_str();
  app.add_flag("--movie,!--no-movie", demo.movie, "Also encode OUT/star.webm from the images (FFmpeg builds)");
  std::string compression;
  app.add_option("--dump-compression", compression,
                 "Dump pixels: lz4 (the default), zstd, zstd:LEVEL or none; unset: KILN_DUMP_COMPRESSION where set");
  app.add_flag("--gallery", demo.gallery, "Every view kind: lon/lat, polar caps, a cut hemisphere, a stereo pair");
  if (const std::optional<int> status = cli::parseCommandLine(app, argc, argv)) return *status;

  return cli::runCommand("demo", [&] {
    demo.encode = kiln::formats::chooseCompression(compression);
    demo.bricks = scenes::parseBrickCounts(bricks);
    std::tie(demo.width, demo.height) = cli::parseSize(imageSize, "--image");
    demo.extensions = cli::splitList(formats);
    const pipelines::DemoSummary s = pipelines::runDemo(demo, cli::progressLine);
    fmt::print("rendered {} bricks into {} dump files in {:.2f} s of render time\n", s.bricks, s.dumpFiles, s.renderSeconds);
    const finish::FinishSummary& f = s.finish;
    fmt::print("finished {} dump steps in {:.2f} s: {} images written, {} already present, in {}\n", f.stepsFinished,
               f.seconds, f.imagesWritten, f.imagesKept, s.imageFolder.string());
    if (!f.ok()) {
      for (const std::string& failure : f.failures) fmt::print(stderr, "kiln demo: {}\n", failure);
      return 1;
    }
#if KILN_HAVE_FFMPEG
    if (demo.movie && std::find(demo.extensions.begin(), demo.extensions.end(), "png") != demo.extensions.end()) {
      pipelines::MovieFolderOptions m;
      m.imageFolder = s.imageFolder;
      m.views = {"star"};
      m.output = demo.outputFolder / "star.webm";
      m.movie.framesPerSecond = 8;
      m.movie.preset = "fast";
      cli::printMovieSummary(pipelines::makeMovieFromFolder(m), m.output.string());
    }
#endif
    return 0;
  });
}
