// SPDX-License-Identifier: Apache-2.0
// `kiln bench accuracy`: what each accuracy choice costs. The reference
// scene's analytic volumes are rendered while one knob at a time moves away
// from the default (trilinear, half a cell, opacity correction, early
// termination at 0.999, f16 partials, zstd 1); each point gets its best-of-N
// time per frame and its error against a converged render of the analytic
// field itself (RMSE, PSNR, max abs, linear premultiplied RGBA).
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
  int zstdLevel = 1;
  double seconds = 0;          // per frame, best of the repeats (render + partial encode/decode)
  double rmse = 0, psnr = 0, maxAbs = 0;
  std::uint64_t partialBytes = 0;  // the frame's partial, encoded
};

struct ConvergenceRow {
  std::string volume, reconstruction;
  std::vector<double> steps, errors;  // RMSE against the same filter at 1/64 cell
  std::vector<double> orders;         // log2(e(h) / e(h / 2))
};

struct AccuracyReport {
  std::vector<AccuracyPoint> points;
  std::vector<ConvergenceRow> convergence;
};

AccuracyReport runAccuracySweep(const AccuracyOptions& options);

// accuracy.csv, accuracy.md (table + convergence), written atomically into `folder`.
void writeAccuracyReport(const AccuracyReport& report, const std::filesystem::path& folder);

}  // namespace kiln::evaluation
