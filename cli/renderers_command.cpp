// SPDX-License-Identifier: Apache-2.0
// kiln renderers: the registered renderer plugins.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli_support.h"
#include "kiln/render/renderer.h"

int main(int argc, char** argv) {
  CLI::App app{"List the registered renderer plugins", "kiln renderers"};
  if (const std::optional<int> status = kiln::cli::parseCommandLine(app, argc, argv)) return *status;
  return kiln::cli::runCommand("renderers", [] {
    for (const std::string& name : kiln::render::rendererNames()) fmt::print("{}\n", name);
    return 0;
  });
}
