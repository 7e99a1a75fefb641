// SPDX-License-Identifier: Apache-2.0
#include "kiln/evaluation/accuracy.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <span>

#include <fmt/format.h>

#include "kiln/core/camera_rays.h"
#include "kiln/core/atomic_file.h"
#include "kiln/core/error.h"
#include "kiln/formats/dump.h"
#include "kiln/scenes/reference_scene.h"
#include "kiln/render/renderer.h"

namespace kiln::evaluation {
using namespace kiln::scenes;
namespace {

using Clock = std::chrono::steady_clock;

struct Setup {
  View view;
  render::TransferFunction transfer = render::TransferFunction::ramp(1);
  render::GridFrame grid;
  ScalarField field;
  Box3 box;
};

// The converged answer: the analytic field itself along each ray, midpoint
// samples every 1/64 cell, classification and opacity correction in double.
RgbaImage analyticReference(const Setup& s, double cell) {
  const CameraRays rays(s.view);
  const double h = cell / 64.0;
  const double exponent = h / s.view.opacityUnitLength;
  RgbaImage out(s.view.width, s.view.height);
#pragma omp parallel for schedule(dynamic, 2)
  for (int y = 0; y < s.view.height; ++y)
    for (int x = 0; x < s.view.width; ++x) {
      const Ray ray = rays.throughPixel(x, y);
      double t0, t1;
      if (!intersect(ray, s.box, t0, t1)) continue;
      t0 = std::max(t0, 0.0);
      double r = 0, g = 0, b = 0, a = 0;
      for (double t = t0 + 0.5 * h; t < t1 && a < 1 - 1e-9; t += h) {
        const render::StraightRgba c = s.transfer.evaluate(s.field(ray.origin + t * ray.direction));
        const double alpha = c.a >= 1 ? 1.0 : -std::expm1(exponent * std::log1p(-static_cast<double>(c.a)));
        const double w = (1 - a) * alpha;
        r += w * c.r, g += w * c.g, b += w * c.b, a += w;
      }
      out.at(x, y) = {static_cast<float>(r), static_cast<float>(g), static_cast<float>(b), static_cast<float>(a)};
    }
  return out;
}

struct Difference {
  double rmse = 0, maxAbs = 0;
};

Difference difference(const RgbaImage& got, const RgbaImage& reference) {
  double sum = 0, worst = 0;
  for (std::size_t i = 0; i < got.pixels.size(); ++i) {
    const PremultipliedRgba &q = got.pixels[i], &r = reference.pixels[i];
    for (double d : {q.r - r.r, q.g - r.g, q.b - r.b, q.a - r.a}) {
      sum += d * d;
      worst = std::max(worst, std::abs(d));
    }
  }
  return {std::sqrt(sum / (4.0 * static_cast<double>(got.pixels.size()))), worst};
}

// The point's errors against the analytic field and against the same cells converged.
void errors(const RgbaImage& got, const RgbaImage& analytic, const RgbaImage& sameCells, AccuracyPoint& p) {
  const Difference a = difference(got, analytic), c = difference(got, sameCells);
  p.rmse = a.rmse, p.maxAbs = a.maxAbs;
  p.psnr = p.rmse > 0 ? -20 * std::log10(p.rmse) : 999;
  p.rmseCells = c.rmse, p.maxAbsCells = c.maxAbs;
}

PixelPrecision precisionOf(const std::string& name) {
  for (PixelPrecision q : {PixelPrecision::U8, PixelPrecision::U16, PixelPrecision::F16, PixelPrecision::F32})
    if (name == toString(q)) return q;
  throw InvalidArgument(fmt::format("precision '{}'", name));
}

// One frame: render the single brick, then the partial's trip through a dump
// (encode at the precision, decode), as a finish job would see it.
RgbaImage renderPoint(const Setup& s, const SampledBrick& brick, AccuracyPoint& p, int repeats) {
  View view = s.view;
  const double cell = s.grid.cellSize[0];
  view.step = p.stepCells * cell;
  view.opacityCorrection = p.opacityCorrection;
  view.earlyTermination = p.earlyTermination;
  view.reconstruction = p.reconstruction == "nearest"        ? Reconstruction::Nearest
                        : p.reconstruction == "cubic-bspline" ? Reconstruction::CubicBSpline
                                                              : Reconstruction::Trilinear;
  view.precision = precisionOf(p.precision);
  view.integration = p.integration == "pre-integrated" ? Integration::PreIntegrated : Integration::PointSampled;
  view.maxError = p.maxError;
  const auto renderer = render::createRenderer("raycast");
  PartialPlane decoded;
  p.seconds = 1e30;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = Clock::now();
    render::RenderStats stats;
    const PartialPlane partial = renderer->render(brick.brick, view, 0, {0, &stats});
    p.blocksOverBudget = stats.blocksOverBudget;
    const formats::EncodeOptions encode = formats::withCompression({}, p.compression);
    const std::vector<std::byte> record = formats::encodePartialRecord(partial, view, encode);
    const std::vector<std::byte> file = formats::assembleDump({}, {formats::encodeViewRecord(view), record});
    const formats::DumpReader reader(file, "accuracy");
    decoded = reader.readPartial(reader.index().back());
    p.seconds = std::min(p.seconds, std::chrono::duration<double>(Clock::now() - t0).count());
    p.partialBytes = record.size();
  }
  RgbaImage image(view.width, view.height);
  for (int y = decoded.rect.y0; y < decoded.rect.y1; ++y)
    for (int x = decoded.rect.x0; x < decoded.rect.x1; ++x) image.at(x, y) = decoded.at(x, y);
  return image;
}

// The converged render of the same cells: point-sampled at 1/32 cell, f32
// partials, with the points' early termination (so only the integration differs).
RgbaImage sameCellsReference(const Setup& s, const SampledBrick& brick, const std::string& reconstruction = "trilinear") {
  AccuracyPoint fine;
  fine.reconstruction = reconstruction;
  fine.stepCells = 1.0 / 32;
  fine.precision = "f32";
  fine.compression = "none";
  return renderPoint(s, brick, fine, 1);
}

// The sharp variant: the scene's colours, opacity only in a narrow band
// (6 % of the range at its foot) around the middle value.
render::TransferFunction sharpTransfer(const render::TransferFunction& scene) {
  std::vector<render::TransferFunction::OpacityPoint> band{{0, 0}, {0.47f, 0}, {0.5f, 0.8f}, {0.53f, 0}, {1, 0}};
  return render::TransferFunction(scene.colorPoints(), band);
}

// Point sampling and pre-integration over the step, against the same cells.
void integrationSweep(const Setup& s, const SampledBrick& brick, const std::string& volume, const RgbaImage& analytic,
                      const RgbaImage& sameCells, int repeats, std::vector<AccuracyPoint>& points,
                      const std::function<void(const std::string&)>& say) {
  for (const char* integration : {"point-sampled", "pre-integrated"})
    for (double step : {4.0, 2.0, 1.0, 0.5, 0.25, 0.125}) {
      AccuracyPoint p;
      p.volume = volume, p.knob = "integration x step", p.reconstruction = "trilinear";
      p.integration = integration;
      p.stepCells = step;
      p.setting = fmt::format("{} {} cell", integration, step);
      errors(renderPoint(s, brick, p, repeats), analytic, sameCells, p);
      say(fmt::format("{} {}: {:.2f} ms, RMSE {:.2e} (same cells), {:.2e} (analytic)", volume, p.setting,
                      1e3 * p.seconds, p.rmseCells, p.rmse));
      points.push_back(p);
    }
  // The error budget over lattices of 1/4 and 1/8 cell (steps up to 2 and 1 cells).
  for (const auto& [budget, lattice] : {std::pair{1e-1, 0.25}, {3e-2, 0.25}, {1e-2, 0.25}, {3e-3, 0.25}, {1e-3, 0.25},
                                        {3e-3, 0.125}, {1e-3, 0.125}, {3e-4, 0.125}}) {
    AccuracyPoint p;
    p.volume = volume, p.knob = "error budget", p.reconstruction = "trilinear";
    p.stepCells = lattice;
    p.maxError = budget;
    p.setting = fmt::format("budget {:g} (lattice {} cell)", budget, lattice);
    errors(renderPoint(s, brick, p, repeats), analytic, sameCells, p);
    say(fmt::format("{} {}: {:.2f} ms, max abs {:.2e} = {:.2f} x budget, RMSE {:.2e} (same cells); {} blocks over", volume,
                    p.setting, 1e3 * p.seconds, p.maxAbsCells, p.maxAbsCells / budget, p.rmseCells, p.blocksOverBudget));
    points.push_back(p);
  }
}

// The cheapest point of each integration within `budget` of the same cells.
EqualErrorRow equalError(const std::vector<AccuracyPoint>& points, const std::string& volume, double budget) {
  EqualErrorRow row{volume, budget};
  for (const AccuracyPoint& p : points) {
    if (p.volume != volume || p.rmseCells > budget) continue;
    if (p.knob == "error budget" && (row.budgetSeconds == 0 || p.seconds < row.budgetSeconds))
      row.budgetSeconds = p.seconds, row.budgetAsked = p.maxError;
    if (p.knob != "integration x step") continue;
    double& seconds = p.integration == "pre-integrated" ? row.preSeconds : row.pointSeconds;
    double& step = p.integration == "pre-integrated" ? row.preStep : row.pointStep;
    if (seconds == 0 || p.seconds < seconds) seconds = p.seconds, step = p.stepCells;
  }
  return row;
}

}  // namespace

AccuracyReport runAccuracySweep(const AccuracyOptions& o) {
  AccuracyReport report;
  const auto say = [&](const std::string& line) {
    if (o.progress) o.progress(line);
  };
  for (const std::string& volume : o.volumes) {
    ReferenceScene scene = loadReferenceScene(o.scene, o.opacityScale);
    Setup s;
    s.view = scene.view;
    s.view.width = s.view.height = o.size;
    s.transfer = scene.transfer;
    s.grid = unitCubeGrid(o.cells);
    s.field = referenceField(volume);
    s.box = {{-1, -1, -1}, {1, 1, 1}};
    const double cell = s.grid.cellSize[0];
    s.view.opacityUnitLength = cell;  // the scene's opacities are per cell
    // Two ghost layers: the cubic B-spline reads two cells around a sample.
    const SampledBrick brick = sampleBrick(s.field, s.grid, {{0, 0, 0}, {o.cells, o.cells, o.cells}}, 2, 0, s.transfer);
    say(fmt::format("{}: converged references (analytic field, 1/64 cell; same cells, 1/32 cell)...", volume));
    const RgbaImage reference = analyticReference(s, cell);
    const RgbaImage sameCells = sameCellsReference(s, brick);

    std::vector<AccuracyPoint> points;
    const auto add = [&](std::string knob, std::string setting, auto&& change) {
      AccuracyPoint p;
      p.volume = volume, p.knob = std::move(knob), p.setting = std::move(setting), p.reconstruction = "trilinear";
      change(p);
      // Another filter converges to its own reconstruction of the cells.
      const RgbaImage own = p.reconstruction == "trilinear" ? RgbaImage() : sameCellsReference(s, brick, p.reconstruction);
      errors(renderPoint(s, brick, p, o.repeats), reference, own.pixels.empty() ? sameCells : own, p);
      say(fmt::format("{} {} {}: {:.2f} ms, RMSE {:.2e}", volume, p.knob, p.setting, 1e3 * p.seconds, p.rmse));
      points.push_back(p);
    };
    for (const char* filter : {"nearest", "trilinear", "cubic-bspline"})
      for (double step : {1.0, 0.5, 0.25, 0.125})
        add("step x filter", fmt::format("{} {} cell", filter, step), [&](AccuracyPoint& p) {
          p.reconstruction = filter;
          p.stepCells = step;
        });
    for (double step : {1.0, 0.5, 0.25})
      add("opacity correction off", fmt::format("{} cell", step), [&](AccuracyPoint& p) {
        p.opacityCorrection = false;
        p.stepCells = step;
      });
    {
      // Early termination matters only where rays become opaque: the scene's
      // "ref" variant (opacity scale 1), against its own converged reference.
      Setup opaque = s;
      opaque.transfer = loadReferenceScene(o.scene, 1.0).transfer;
      const SampledBrick opaqueBrick =
          sampleBrick(opaque.field, opaque.grid, {{0, 0, 0}, {o.cells, o.cells, o.cells}}, 2, 0, opaque.transfer);
      const RgbaImage opaqueReference = analyticReference(opaque, cell);
      const RgbaImage opaqueCells = sameCellsReference(opaque, opaqueBrick);
      for (double et : {1.0, 0.999, 0.99, 0.95}) {
        AccuracyPoint p;
        p.volume = volume, p.knob = "early termination (opaque variant)";
        p.setting = et >= 1 ? "off" : fmt::format("{}", et);
        p.reconstruction = "trilinear";
        p.earlyTermination = et;
        errors(renderPoint(opaque, opaqueBrick, p, o.repeats), opaqueReference, opaqueCells, p);
        say(fmt::format("{} {} {}: {:.2f} ms, RMSE {:.2e}", volume, p.knob, p.setting, 1e3 * p.seconds, p.rmse));
        points.push_back(p);
      }
    }
    for (const char* precision : {"u8", "u16", "f16", "f32"})
      add("partial precision", precision, [&](AccuracyPoint& p) { p.precision = precision; });
    for (const char* compression : {"none", "lz4", "zstd:1", "zstd:9"})
      add("dump compression", compression, [&](AccuracyPoint& p) { p.compression = compression; });
    integrationSweep(s, brick, volume, reference, sameCells, o.repeats, points, say);
    report.equalError.push_back(equalError(points, volume, 1e-3));
    {
      // The sharp variant: a narrow opaque band, at the scene's full opacity.
      Setup sharp = s;
      sharp.transfer = sharpTransfer(s.transfer);
      const SampledBrick sharpBrick =
          sampleBrick(sharp.field, sharp.grid, {{0, 0, 0}, {o.cells, o.cells, o.cells}}, 2, 0, sharp.transfer);
      const std::string name = volume + " sharp";
      say(fmt::format("{}: converged references...", name));
      integrationSweep(sharp, sharpBrick, name, analyticReference(sharp, cell), sameCellsReference(sharp, sharpBrick),
                       o.repeats, points, say);
      report.equalError.push_back(equalError(points, name, 1e-3));
    }
    report.points.insert(report.points.end(), points.begin(), points.end());
    for (const AccuracyPoint& p : points)
      if (p.maxError > 0 && p.blocksOverBudget == 0)
        report.worstBudgetRatio = std::max(report.worstBudgetRatio, p.maxAbsCells / p.maxError);

    // Convergence in the step for each filter, against the same filter at 1/64 cell.
    for (const char* filter : {"nearest", "trilinear", "cubic-bspline"}) {
      AccuracyPoint fine;
      fine.reconstruction = filter;
      fine.stepCells = 1.0 / 64;
      fine.earlyTermination = 1;
      fine.precision = "f32";
      const RgbaImage converged = renderPoint(s, brick, fine, 1);
      ConvergenceRow row{volume, filter, {}, {}, {}};
      for (double step : {1.0, 0.5, 0.25, 0.125}) {
        AccuracyPoint p = fine;
        p.stepCells = step;
        row.steps.push_back(step);
        row.errors.push_back(difference(renderPoint(s, brick, p, 1), converged).rmse);
      }
      for (std::size_t i = 0; i + 1 < row.errors.size(); ++i)
        row.orders.push_back(std::log2(row.errors[i] / row.errors[i + 1]));
      say(fmt::format("{} {}: RMSE {:.2e} {:.2e} {:.2e} {:.2e} at 1, 1/2, 1/4, 1/8 cell; orders {:.2f} {:.2f} {:.2f}",
                      volume, filter, row.errors[0], row.errors[1], row.errors[2], row.errors[3], row.orders[0],
                      row.orders[1], row.orders[2]));
      report.convergence.push_back(std::move(row));
    }
  }
  return report;
}

void writeAccuracyReport(const AccuracyReport& report, const std::filesystem::path& folder) {
  std::string csv = "volume,knob,setting,reconstruction,integration,max_error,step_cells,opacity_correction,early_termination,"
                    "precision,compression,seconds,rmse_cells,max_abs_cells,rmse,psnr_db,max_abs,partial_bytes,"
                    "blocks_over_budget\n";
  std::string md = "| volume | knob | setting | ms / frame | RMSE vs same cells | max abs | RMSE vs analytic | "
                   "max abs | partial bytes |\n|---|---|---|---:|---:|---:|---:|---:|---:|\n";
  for (const AccuracyPoint& p : report.points) {
    csv += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{:.6f},{:.6e},{:.6e},{:.6e},{:.2f},{:.6e},{},{}\n", p.volume, p.knob,
                       p.setting, p.reconstruction, p.integration, p.maxError, p.stepCells, p.opacityCorrection ? 1 : 0,
                       p.earlyTermination, p.precision, p.compression, p.seconds, p.rmseCells, p.maxAbsCells, p.rmse,
                       p.psnr, p.maxAbs, p.partialBytes, p.blocksOverBudget);
    md += fmt::format("| {} | {} | {} | {:.1f} | {:.2e} | {:.3f} | {:.2e} | {:.3f} | {} |\n", p.volume, p.knob,
                      p.setting, 1e3 * p.seconds, p.rmseCells, p.maxAbsCells, p.rmse, p.maxAbs, p.partialBytes);
  }
  md += "\nTime at equal error: the cheapest measured step of each integration whose RMSE against the same cells "
        "is at most the budget (steps 4 .. 1/8 cell):\n\n"
        "| volume | RMSE | point-sampled ms (step) | pre-integrated ms (step) | error budget ms (budget) | "
        "best fixed / budget |\n|---|---:|---:|---:|---:|---:|\n";
  for (const EqualErrorRow& e : report.equalError) {
    const auto cellOf = [](double seconds, double step) {
      return seconds > 0 ? fmt::format("{:.1f} ({} cell)", 1e3 * seconds, step) : std::string("none");
    };
    double fixed = e.pointSeconds > 0 ? e.pointSeconds : e.preSeconds;
    if (e.preSeconds > 0 && e.preSeconds < fixed) fixed = e.preSeconds;
    md += fmt::format("| {} | {:.0e} | {} | {} | {} | {} |\n", e.volume, e.budget, cellOf(e.pointSeconds, e.pointStep),
                      cellOf(e.preSeconds, e.preStep),
                      e.budgetSeconds > 0 ? fmt::format("{:.1f} ({:g})", 1e3 * e.budgetSeconds, e.budgetAsked)
                                          : std::string("none"),
                      fixed > 0 && e.budgetSeconds > 0 ? fmt::format("{:.2f}x", fixed / e.budgetSeconds)
                                                       : std::string("-"));
  }
  md += fmt::format("\nError budget: over every budgeted point whose render found no block over the budget at its "
                    "lattice step (RenderStats::blocksOverBudget 0; the others are flagged, the budget being below "
                    "what the lattice itself reaches there), the largest per-channel error against the same cells is "
                    "{:.2f} x its budget (1 or less: met).\n", report.worstBudgetRatio);
  md += "\nConvergence in the step (RMSE against the same filter at 1/64 cell; order = log2 of successive ratios). "
        "The samples are a Riemann sum of opacity segments: second order where the integrand is continuous and "
        "fades to zero at the volume's faces (the star), first order where the lattice's arbitrary start inside the "
        "first step matters (Marschner-Lobb is nonzero at the faces) or where nearest reconstruction jumps at every "
        "cell face:\n\n"
        "| volume | filter | 1 cell | 1/2 | 1/4 | 1/8 | orders |\n|---|---|---:|---:|---:|---:|---|\n";
  for (const ConvergenceRow& c : report.convergence)
    md += fmt::format("| {} | {} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {:.2f}, {:.2f}, {:.2f} |\n", c.volume,
                      c.reconstruction, c.errors[0], c.errors[1], c.errors[2], c.errors[3], c.orders[0], c.orders[1],
                      c.orders[2]);
  std::filesystem::create_directories(folder);
  writeFileAtomically(folder / "accuracy.csv", std::as_bytes(std::span(csv.data(), csv.size())));
  writeFileAtomically(folder / "accuracy.md", std::as_bytes(std::span(md.data(), md.size())));
}

}  // namespace kiln::evaluation
