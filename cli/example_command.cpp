// SPDX-License-Identifier: Apache-2.0
// kiln example wrf|cm1 OUT.nc: a small synthetic storm to try kiln render on.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli_support.h"
#include "kiln/core/error.h"
#include "kiln/formats/solver_file.h"

int main(int argc, char** argv) {
  CLI::App app{"Write a small synthetic solver file (wrf or cm1 layout) to try kiln render", "kiln example"};
  std::string kind, out;
  app.add_option("KIND", kind, "wrf or cm1")->required();
  app.add_option("OUT", out, "netCDF file to write")->required();
  if (const std::optional<int> status = kiln::cli::parseCommandLine(app, argc, argv)) return *status;
  return kiln::cli::runCommand("example", [&] {
    kiln::formats::SyntheticStorm storm;
    storm.nx = 96, storm.ny = 80, storm.nz = 40, storm.times = 3;
    if (kind == "wrf") kiln::formats::writeWrfExample(out, storm);
    else if (kind == "cm1") kiln::formats::writeCm1Example(out, storm);
    else throw kiln::InvalidArgument(fmt::format("example '{}': expected wrf or cm1", kind));
    fmt::print("wrote {} ({} layout, {}x{}x{} cells, {} times)\n", out, kind, storm.nx, storm.ny, storm.nz, storm.times);
    return 0;
  });
}
