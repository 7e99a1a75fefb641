// SPDX-License-Identifier: Apache-2.0
// `kiln`: one binary, sub-commands. Each sub-command validates all of its
// arguments before doing any work. CLI11 lives in this file only (it is slow
// to compile).
#include <chrono>
#include <cstdio>
#include <iostream>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "kiln/core/error.h"
#include "kiln/finish/finish_span.h"
#include "kiln/formats/dump.h"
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

int runInfo(const std::vector<std::string>& files) {
  int status = 0;
  for (const std::string& file : files) {
    try {
      const kiln::formats::DumpContents dump = kiln::formats::readDumpFile(file);
      fmt::print("{}: kiln dump {}.{}, dump {}, writer {} of {}, {} views, {} partials\n", file,
                 kiln::formats::kDumpFormatMajor, kiln::formats::kDumpFormatMinor, dump.header.dumpNumber,
                 dump.header.writerIndex, dump.header.writerCount, dump.views.size(), dump.partials.size());
      for (const kiln::View& v : dump.views) fmt::print("  {}\n", kiln::toString(v));
      for (const kiln::PartialPlane& p : dump.partials)
        fmt::print("  partial: view {}, brick {}, box {}, rect {}{}\n", p.viewId, p.brickId, kiln::toString(p.brickBox),
                   kiln::toString(p.rect), p.empty() ? " (empty)" : "");
    } catch (const kiln::Error& e) {
      fmt::print(stderr, "kiln info: {}\n", e.what());
      status = 1;
    }
  }
  return status;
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

  // kiln info
  std::vector<std::string> infoFiles;
  auto* infoCmd = app.add_subcommand("info", "Verify dump files and print what they hold");
  infoCmd->add_option("FILE", infoFiles, "Dump files (*.kiln)")->required();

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
    if (infoCmd->parsed()) return runInfo(infoFiles);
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
