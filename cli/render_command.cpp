// SPDX-License-Identifier: Apache-2.0
// kiln render INPUT --var NAME [...]   solver output (netCDF, HDF5) to dumps or an image
// kiln render --scene SCENE.json --volume FILE.raw|ml|star [...]   the reference scene
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli_support.h"
#include "kiln/core/error.h"
#include "kiln/core/whole_numbers.h"
#include "kiln/jobs/mpi_session.h"
#include "kiln/pipelines/scene_render.h"
#include "kiln/scenes/decomposition.h"
#if KILN_HAVE_SOLVER_IO
#include "kiln/pipelines/solver_render.h"
#endif

namespace {

using namespace kiln;

int renderReferenceScene(pipelines::SceneRenderOptions scene) {
  if (scene.volume.empty()) throw InvalidArgument("--scene needs --volume FILE.raw (or ml / star)");
  if (scene.image.empty() && scene.dumpRoot.empty() && scene.repeat == 0)
    throw InvalidArgument("kiln render --scene needs --image FILE, --out DUMPDIR or --repeat R");
  const pipelines::SceneRenderSummary r = pipelines::renderScene(scene);
  if (scene.repeat > 0)
    fmt::print("{{\"tool\": \"kiln\", \"scene\": \"{}\", \"volume\": \"{}\", \"alpha_scale\": {}, \"threads\": {}, "
               "\"bricks\": \"{}x{}x{}\", \"runs\": {}, \"best_s\": {:.5f}, \"samples\": {:.0f}, \"samples_taken\": {}}}\n",
               scene.scene.string(), scene.volume, scene.opacityScale, scene.threads, scene.bricks[0], scene.bricks[1],
               scene.bricks[2], r.runs, r.bestSeconds, r.nominalSamples, r.samplesTaken);
  if (!scene.image.empty()) fmt::print(stderr, "kiln: image {}\n", scene.image.string());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Render a variable of solver output (netCDF WRF/CM1, HDF5), or the reference scene, into dumps or an image",
               "kiln render"};
  pipelines::SceneRenderOptions scene;
  std::string bricks, renderSpacing, imageSize, order = "C", range, log, symmetric, percentiles;
  std::filesystem::path image, dumpRoot;
  int threads = 0;
  app.add_option("--scene", scene.scene, "A reference scene (scene.json format; 'builtin:reference' is built in) instead of INPUT");
  app.add_option("--volume", scene.volume, "The scene's volume: a raw file in its layout, or ml / star (analytic)");
  app.add_option("--opacity-scale", scene.opacityScale, "Scene opacity factor (the 'thin' variant is 0.05)")->capture_default_str();
  app.add_option("--repeat", scene.repeat, "Render the scene R times; print one JSON line with the best time");
  std::string integration = "point-sampled";
  app.add_option("--integration", integration, "With --scene: point-sampled or pre-integrated (views files: integration = ...)")
      ->capture_default_str();
  app.add_option("--step-cells", scene.stepCells, "With --scene: the step in cells instead of the scene's");
  app.add_option("--max-error", scene.maxError,
                 "With --scene: the error budget (each pixel within it of the converged render; views files: error = ...)");
  app.add_option("--out", dumpRoot, "Dump folder for kiln finish");
  app.add_option("--image", image, "Also finish the first view straight into this image");
  app.add_option("--bricks", bricks, "Split NXxNYxNZ as solver ranks would (default: bricks of ~96 cells)");
  app.add_option("--threads", threads, "Render threads (0: the cores this process may use)")->capture_default_str();
  std::string compression;
  app.add_option("--dump-compression", compression,
                 "Dump pixels: lz4 (the default), zstd, zstd:LEVEL or none; unset: KILN_DUMP_COMPRESSION where set");
#if KILN_HAVE_SOLVER_IO
  pipelines::SolverRenderOptions render;
  app.add_option("INPUT", render.input, "FILE.nc, or FILE.h5:/group/dataset");
  app.add_option("--var", render.variable, "NAME, A+B+C (e.g. QCLOUD+QRAIN+QICE), speed(U,V,W) or wind");
  app.add_option("--time", render.times, "Time index T, A:B or all (dump number = time index)")->capture_default_str();
  app.add_option("--views", render.viewsFile, "Views file (TOML); default: one oblique view of the domain");
  app.add_option("--size", imageSize, "Image size WxH for views that do not set it (default 800x600)");
  app.add_option("--range", range, "Value range LOW:HIGH mapped onto the colour map");
  app.add_option("--log", log, "Log scale; LOW:HIGH in data units, or 'auto' (percentiles)");
  app.add_option("--symmetric", symmetric, "Signed field: range -M:M with M given or 'auto'; diverging map");
  app.add_option("--percentiles", percentiles, "Automatic range from percentiles LOW:HIGH (default 1:99)");
  app.add_option("--colormap", render.colormap, "viridis, magma, inferno, plasma, cividis, coolwarm, grey, white")
      ->capture_default_str();
  app.add_option("--colormap-file", render.colormapFile, "Lines 'f r g b [a]', or 256 lines 'r g b [a]'");
  app.add_option("--opacity", render.opacity, "Opacity per cell at the top of the range")->capture_default_str();
  app.add_option("--spacing", renderSpacing, "Cell size DX,DY,DZ overriding the file's");
  app.add_option("--vertical-scale", render.verticalScale, "Stretch the vertical cell size")->capture_default_str();
  app.add_option("--order", order, "HDF5 dimension order: C (x last) or F (x first)")->capture_default_str();
#endif
  if (const std::optional<int> status = cli::parseCommandLine(app, argc, argv)) return *status;

  // An option of the other mode would be ignored without a word: refused.
  const auto refuseGiven = [&](std::initializer_list<const char*> flags, const char* why) {
    for (const char* flag : flags)
      if (app.count(flag) > 0) throw InvalidArgument(fmt::format("{}: {}", flag[0] == '-' ? flag : "INPUT", why));
  };
  return cli::runCommand("render", [&]() -> int {
    if (!scene.scene.empty()) {
#if KILN_HAVE_SOLVER_IO
      refuseGiven({"INPUT", "--var", "--time", "--views", "--size", "--range", "--log", "--symmetric", "--percentiles",
                   "--colormap", "--colormap-file", "--opacity", "--spacing", "--vertical-scale", "--order"},
                  "applies to solver files, not to --scene (a scene's view and transfer function are in its scene.json)");
#endif
      if (!bricks.empty()) scene.bricks = scenes::parseBrickCounts(bricks);
      if (const auto i = integrationFromString(integration)) scene.integration = *i;
      else throw InvalidArgument(fmt::format("--integration '{}': expected point-sampled or pre-integrated", integration));
      scene.threads = threads;
      scene.encode = formats::chooseCompression(compression);
      scene.image = image;
      scene.dumpRoot = dumpRoot;
      return renderReferenceScene(scene);
    }
    refuseGiven({"--volume", "--opacity-scale", "--repeat", "--integration", "--step-cells", "--max-error"},
                "applies to --scene only (for solver files a views file sets integration = ... and error = ...)");
#if KILN_HAVE_SOLVER_IO
    if (render.input.empty() || render.variable.empty())
      throw InvalidArgument("kiln render needs INPUT and --var NAME (or --scene SCENE.json --volume FILE)");
    render.image = image;
    render.dumpRoot = dumpRoot;
    render.threads = threads;
    render.encode = formats::chooseCompression(compression);
    // Under mpirun every rank reads and renders its own brick.
    jobs::MpiSession mpi;
    render.mpi = &mpi;
    render.progress = mpi.rank() == 0 ? cli::progressLine : std::function<void(const std::string&)>{};
    auto& sc = render.scaling;
    if (!range.empty()) {
      sc.mode = pipelines::Scaling::Mode::Range;
      std::tie(sc.low, sc.high) = cli::parsePair(range, "--range");
    }
    if (!log.empty()) {
      sc.mode = pipelines::Scaling::Mode::Log;
      if (log != "auto") std::tie(sc.low, sc.high) = cli::parsePair(log, "--log");
    }
    if (!symmetric.empty()) {
      sc.mode = pipelines::Scaling::Mode::Symmetric;
      if (symmetric != "auto") {
        const std::optional<double> m = wholeFiniteNumber(symmetric);
        if (!m || !(*m > 0))
          throw InvalidArgument(fmt::format("--symmetric '{}': expected auto or a number M > 0 (the range -M:M)", symmetric));
        sc.high = *m;
      }
    }
    if (!percentiles.empty()) std::tie(sc.lowPercentile, sc.highPercentile) = cli::parsePair(percentiles, "--percentiles");
    if (!bricks.empty()) render.bricks = scenes::parseBrickCounts(bricks);
    if (!renderSpacing.empty()) render.spacing = cli::parsePositiveTriple(renderSpacing, "--spacing", "DX,DY,DZ");
    if (!imageSize.empty()) std::tie(render.width, render.height) = cli::parseSize(imageSize, "--size");
    if (order == "C" || order == "c") render.order = formats::ArrayOrder::C;
    else if (order == "F" || order == "f") render.order = formats::ArrayOrder::Fortran;
    else throw InvalidArgument(fmt::format("--order '{}': expected C or F", order));
    pipelines::SolverRenderSummary s;
    try {
      s = pipelines::renderSolverOutput(render);
    } catch (const std::exception& e) {
      if (mpi.size() == 1) throw;
      // One rank's failure must not leave the others waiting in a collective.
      fmt::print(stderr, "kiln render[rank {}]: {}\n", mpi.rank(), e.what());
      mpi.abort(2);
    }
    if (mpi.rank() != 0) return 0;
    fmt::print("rendered {} of {} ({} times, {} views, {}x{}x{} bricks) in {:.2f} s\n", render.variable, render.input,
               s.times.size(), s.views.size(), s.bricks[0], s.bricks[1], s.bricks[2], s.seconds);
    if (!render.dumpRoot.empty())
      fmt::print("dumps in {}: kiln finish {} --out IMAGES\n", render.dumpRoot.string(), render.dumpRoot.string());
    for (const auto& out : s.images) fmt::print("image {}\n", out.string());
    return 0;
#else
    throw InvalidArgument("kiln render INPUT needs a build with netCDF and HDF5; --scene works without them");
#endif
  });
}
