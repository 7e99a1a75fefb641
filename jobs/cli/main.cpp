// SPDX-License-Identifier: Apache-2.0
// `kiln`: one binary, sub-commands. Each sub-command validates all of its
// arguments before doing any work. CLI11 lives in this file only (it is slow
// to compile).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "kiln/core/error.h"
#include "kiln/finish/finish_span.h"
#include "kiln/formats/dump.h"
#include "kiln/formats/image_io.h"
#include "kiln/jobs/demo.h"
#include "kiln/jobs/features.h"
#include "kiln/render/renderer.h"

namespace {

void progressLine(const std::string& line) { fmt::print(stderr, "kiln: {}\n", line); }

int reportFinish(const kiln::finish::FinishSummary& s, const std::filesystem::path& folder, double seconds) {
  fmt::print("finished {} dump steps in {:.2f} s: {} images written, {} already present, in {}\n", s.stepsFinished,
             seconds, s.imagesWritten, s.imagesKept, folder.string());
  if (s.nonFinitePixels > 0) fmt::print("warning: {} non-finite pixels replaced by the background\n", s.nonFinitePixels);
  if (!s.ok()) {
    fmt::print(stderr, "kiln finish: {} dump steps failed; nothing of them was written:\n", s.failures.size());
    for (const std::string& f : s.failures) fmt::print(stderr, "  {}\n", f);
    return 1;
  }
  return 0;
}

int runDumpInfo(const std::vector<std::string>& files) {
  int status = 0;
  for (const std::string& file : files) {
    try {
      const kiln::formats::DumpReader dump(file);
      const auto& h = dump.header();
      std::size_t partials = 0;
      for (const auto& e : dump.index()) partials += e.type == kiln::formats::RecordType::Partial;
      fmt::print("{}: kiln dump {}.{}, dump {}, writer {} of {}, {} views, {} partials, {} bytes\n", file,
                 kiln::formats::kDumpFormatMajor, kiln::formats::kDumpFormatMinor, h.dumpNumber, h.writerIndex,
                 h.writerCount, dump.views().size(), partials, dump.fileBytes());
      for (const kiln::View& v : dump.views()) fmt::print("  {}\n", kiln::toString(v));
      std::uint64_t raw8 = 0;
      for (const auto& e : dump.index()) {
        if (e.type != kiln::formats::RecordType::Partial) continue;
        const kiln::PartialPlane p = dump.readPartial(e);
        const kiln::formats::PartialStorage s = dump.storageOf(e);
        raw8 += static_cast<std::uint64_t>(p.rect.area()) * 4;
        fmt::print("  partial: view {}, brick {}, layer {}, rect {}, {} of {} tiles stored, {}{}, {} pixel bytes{}\n",
                   p.viewId, p.brickId, p.layer, kiln::toString(p.rect), s.tilesStored, s.tilesTotal,
                   kiln::toString(s.precision), s.compressed ? "+zstd" : "", s.storedBytes, p.empty() ? " (empty)" : "");
      }
      if (raw8 > 0)
        fmt::print("  file / raw 8-bit RGBA rectangles ({} bytes): {:.3f}\n", raw8,
                   static_cast<double>(dump.fileBytes()) / static_cast<double>(raw8));
    } catch (const kiln::Error& e) {
      fmt::print(stderr, "kiln dump info: {}\n", e.what());
      status = 1;
    }
  }
  return status;
}

int runDumpVerify(const std::vector<std::string>& files) {
  int bad = 0;
  for (const std::string& file : files) {
    try {
      kiln::formats::DumpReader(file).verify();
      fmt::print("ok {}\n", file);
    } catch (const kiln::Error& e) {
      fmt::print("BAD {}\n", e.what());
      ++bad;
    }
  }
  fmt::print("{} of {} dump files verified\n", files.size() - static_cast<std::size_t>(bad), files.size());
  return bad == 0 ? 0 : 1;
}

int runCompare(const std::string& a, const std::string& b, double tolerance) {
  const kiln::RgbaImage x = kiln::formats::readImage(a), y = kiln::formats::readImage(b);
  if (x.width != y.width || x.height != y.height)
    throw kiln::InvalidArgument(fmt::format("{} is {}x{} but {} is {}x{}", a, x.width, x.height, b, y.width, y.height));
  double worst = 0;
  long long over = 0;
  for (std::size_t i = 0; i < x.pixels.size(); ++i) {
    const kiln::PremultipliedRgba &p = x.pixels[i], &q = y.pixels[i];
    const double d = std::max({std::abs(p.r - q.r), std::abs(p.g - q.g), std::abs(p.b - q.b), std::abs(p.a - q.a)});
    worst = std::max(worst, d);
    over += d > tolerance + 1e-6;  // 8-bit files: allow for float rounding of a whole step
  }
  fmt::print("{} vs {}: max channel difference {:.5f} ({:.2f}/255), {} of {} pixels above {:.5f}\n", a, b, worst,
             worst * 255, over, x.pixels.size(), tolerance);
  return worst <= tolerance + 1e-6 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"kiln: in-situ volume rendering of Cartesian-grid simulations, from bricks to images"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("kiln ") + KILN_VERSION);

  // kiln demo
  kiln::jobs::DemoOptions demo;
  std::string bricks = "2x2x2", imageSize = "512x512", formats = "png,ppm";
  auto* demoCmd = app.add_subcommand("demo", "Render the analytic star split into bricks, dump, and finish images");
  demoCmd->add_option("--out", demo.outputFolder, "Output folder (dumps/ and images/ go inside)")->capture_default_str();
  demoCmd->add_option("--bricks", bricks, "Brick split NXxNYxNZ (uneven sizes allowed)")->capture_default_str();
  demoCmd->add_option("--grid", demo.gridCells, "Cells per side of the global grid")->capture_default_str();
  demoCmd->add_option("--image", imageSize, "Image size WxH")->capture_default_str();
  demoCmd->add_option("--dumps", demo.dumps, "Number of dump steps (the star evolves)")->capture_default_str();
  demoCmd->add_option("--threads", demo.threads, "Render threads per brick (0: all)")->capture_default_str();
  demoCmd->add_option("--format", formats, "Image formats, comma-separated: png, ppm, exr")->capture_default_str();

  // kiln finish
  kiln::finish::FinishOptions finish;
  std::string finishFormats = "png";
  std::string span;
  auto* finishCmd = app.add_subcommand("finish", "Composite the dumps of a span of dump steps into images");
  finishCmd->add_option("DUMPDIR", finish.dumpRoot, "Folder holding dump.NNNNNN/ folders")->required();
  finishCmd->add_option("--out", finish.outputFolder, "Image folder")->required();
  finishCmd->add_option("--span", span, "Dump numbers FIRST:LAST (inclusive; either may be empty)");
  finishCmd->add_option("--format", finishFormats, "Image formats, comma-separated: png, ppm, exr")->capture_default_str();
  finishCmd->add_flag("--overwrite", finish.overwrite, "Rewrite images that already exist");

  // kiln dump info | verify
  std::vector<std::string> dumpFiles;
  auto* dumpCmd = app.add_subcommand("dump", "Inspect dump files");
  dumpCmd->require_subcommand(1);
  auto* dumpInfo = dumpCmd->add_subcommand("info", "Views, partials, sizes, precision and compression ratio");
  dumpInfo->add_option("FILE", dumpFiles, "Dump files (*.kiln)")->required();
  auto* dumpVerify = dumpCmd->add_subcommand("verify", "Check structure and every checksum; exit 1 if any file is bad");
  dumpVerify->add_option("FILE", dumpFiles, "Dump files (*.kiln)")->required();

  // kiln compare
  std::string compareA, compareB;
  double tolerance = 1.0 / 255;
  auto* compareCmd = app.add_subcommand("compare", "Largest per-channel difference of two images; exit 1 above the tolerance");
  compareCmd->add_option("A", compareA, "Image")->required();
  compareCmd->add_option("B", compareB, "Image")->required();
  compareCmd->add_option("--tolerance", tolerance, "Largest allowed difference (0..1)")->capture_default_str();

  app.add_subcommand("renderers", "List the registered renderer plugins");
  app.add_subcommand("features", "Print what this build has in it, with library versions");

  CLI11_PARSE(app, argc, argv);

  const auto splitList = [](const std::string& text) {
    std::vector<std::string> items;
    std::size_t start = 0;
    while (start <= text.size()) {
      const std::size_t comma = text.find(',', start);
      const std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
      if (!item.empty()) items.push_back(item);
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    return items;
  };

  try {
    const auto start = std::chrono::steady_clock::now();
    const auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
    if (demoCmd->parsed()) {
      demo.bricks = kiln::jobs::parseBrickCounts(bricks);
      if (std::sscanf(imageSize.c_str(), "%dx%d", &demo.width, &demo.height) != 2)
        throw kiln::InvalidArgument(fmt::format("--image '{}': expected WxH, e.g. 512x512", imageSize));
      demo.extensions = splitList(formats);
      const kiln::jobs::DemoSummary s = kiln::jobs::runDemo(demo, progressLine);
      fmt::print("rendered {} bricks into {} dump files in {:.2f} s of render time\n", s.bricks, s.dumpFiles,
                 s.renderSeconds);
      return reportFinish(s.finish, s.imageFolder, elapsed());
    }
    if (finishCmd->parsed()) {
      finish.extensions = splitList(finishFormats);
      if (!span.empty()) {
        const std::size_t colon = span.find(':');
        if (colon == std::string::npos)
          throw kiln::InvalidArgument(fmt::format("--span '{}': expected FIRST:LAST", span));
        const std::string first = span.substr(0, colon), last = span.substr(colon + 1);
        try {
          if (!first.empty()) finish.firstDump = std::stoull(first);
          if (!last.empty()) finish.lastDump = std::stoull(last);
        } catch (const std::exception&) {
          throw kiln::InvalidArgument(fmt::format("--span '{}': expected dump numbers FIRST:LAST", span));
        }
      }
      finish.progress = progressLine;
      const kiln::finish::FinishSummary s = kiln::finish::finishSpan(finish);
      return reportFinish(s, finish.outputFolder, elapsed());
    }
    if (dumpInfo->parsed()) return runDumpInfo(dumpFiles);
    if (dumpVerify->parsed()) return runDumpVerify(dumpFiles);
    if (compareCmd->parsed()) return runCompare(compareA, compareB, tolerance);
    if (app.got_subcommand("features")) {
      for (const kiln::jobs::Feature& f : kiln::jobs::builtFeatures())
        fmt::print("{:<15} {:<4} {}\n", f.name, f.built ? "yes" : "no", f.detail);
      return 0;
    }
    if (app.got_subcommand("renderers")) {
      for (const std::string& name : kiln::render::rendererNames()) fmt::print("{}\n", name);
      return 0;
    }
  } catch (const kiln::Error& e) {
    fmt::print(stderr, "kiln: {}\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "kiln: internal error: {}\n", e.what());
    return 3;
  }
  return 0;
}
