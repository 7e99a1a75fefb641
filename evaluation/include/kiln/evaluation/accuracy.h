// SPDX-License-Identifier: Apache-2.0
// `kiln bench accuracy`: what each accuracy choice costs. The reference
// scene's analytic volumes are rendered while one knob at a time moves away
// from the default (trilinear, half a cell, opacity correction, early
// termination at 0.999, f16 partials, zstd 1); each point gets its best-of-N
// time per frame and two errors (RMSE, max abs, linear premultiplied RGBA):
// against a converged render of the same cells (the renderer's own
// integration error: the main axis) and against the analytic field itself
// (what the grid adds: the data's own error). The integration sweep runs
// point sampling and pre-integration over the step on each volume's thin
// variant and on its sharp variant (a narrow opaque band at the middle of
// the range, an isosurface-like peak).
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace kiln::evaluation {

struct AccuracyOptions {
  std::filesystem::path scene;   // ../shared/bench/scene.json
  int cells = 64;                // the analytic volume sampled on cells^3 (the scene's own is 256)
  int size = 256;                // image width = height
  double opacityScale = 0.05;    // the scene's "thin" variant: rays cross the whole volume
  int repeats = 3;
  std::vector<std::string> volumes{"ml", "star"};
  std::function<void(const std::string&)> progress;
};

struct AccuracyPoint {
  std::string volume, knob, setting;
  std::string reconstruction;
  double stepCells = 0.5;
  bool opacityCorrection = true;
  double earlyTermination = 0.999;
  std::string precision = "f16";
  std::string compression = "lz4";  // dump compression, as `--dump-compression` spells it
  std::string integration = "point-sampled";
  double maxError = 0;         // the view's error budget (0: none)
  std::uint64_t blocksOverBudget = 0;
  double seconds = 0;          // per frame, best of the repeats (render + partial encode/decode)
  double rmse = 0, psnr = 0, maxAbs = 0;  // against the analytic field
  double rmseCells = 0, maxAbsCells = 0;  // against the converged render of the same cells
  std::uint64_t partialBytes = 0;  // the frame's partial, encoded
};

struct ConvergenceRow {
  std::string volume, reconstruction;
  std::vector<double> steps, errors;  // RMSE against the same filter at 1/64 cell
  std::vector<double> orders;         // log2(e(h) / e(h / 2))
};

// The cheapest measured point of each integration that meets an error.
struct EqualErrorRow {
  std::string volume;
  double budget = 1e-3;                  // RMSE against the same cells
  double pointSeconds = 0, preSeconds = 0;  // 0: no point met it
  double pointStep = 0, preStep = 0;
  double budgetSeconds = 0, budgetAsked = 0;  // the error budget's cheapest point that met it, and its budget
};

struct AccuracyReport {
  std::vector<AccuracyPoint> points;
  double worstBudgetRatio = 0;  // over every budgeted point: max abs error against the same cells / budget
  std::vector<ConvergenceRow> convergence;
  std::vector<EqualErrorRow> equalError;
};

AccuracyReport runAccuracySweep(const AccuracyOptions& options);

// accuracy.csv, accuracy.md (table + convergence), written atomically into `folder`.
void writeAccuracyReport(const AccuracyReport& report, const std::filesystem::path& folder);

}  // namespace kiln::evaluation
