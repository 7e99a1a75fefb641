// SPDX-License-Identifier: Apache-2.0
// kiln bench accuracy: time and error of every accuracy knob on the reference scene.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli_support.h"
#include "kiln/evaluation/accuracy.h"

int main(int argc, char** argv) {
  using namespace kiln;
  CLI::App app{"Measurements", "kiln bench"};
  app.require_subcommand(1);
  evaluation::AccuracyOptions accuracy;
  std::filesystem::path out = "accuracy";
  auto* accuracyCmd = app.add_subcommand("accuracy", "Time and error of every accuracy knob on the reference scene");
  accuracyCmd->add_option("--scene", accuracy.scene, "The reference scene (default: the built-in copy)");
  accuracyCmd->add_option("--cells", accuracy.cells, "Cells per side the analytic volumes are sampled on")->capture_default_str();
  accuracyCmd->add_option("--size", accuracy.size, "Image width and height")->capture_default_str();
  accuracyCmd->add_option("--opacity-scale", accuracy.opacityScale, "Scene opacity scale (0.05: the thin variant)")
      ->capture_default_str();
  accuracyCmd->add_option("--repeats", accuracy.repeats, "Timed runs per point (the best counts)")->capture_default_str();
  accuracyCmd->add_option("--out", out, "Folder for accuracy.csv and accuracy.md")->capture_default_str();
  if (const std::optional<int> status = cli::parseCommandLine(app, argc, argv)) return *status;
  return cli::runCommand("bench", [&] {
    accuracy.progress = cli::progressLine;
    const evaluation::AccuracyReport report = evaluation::runAccuracySweep(accuracy);
    evaluation::writeAccuracyReport(report, out);
    fmt::print("{} points; {}/accuracy.csv and accuracy.md (plot: scripts/plot_accuracy.py)\n", report.points.size(),
               out.string());
    return 0;
  });
}
