// SPDX-License-Identifier: Apache-2.0
#include "kiln/scenes/star_run.h"

#include <memory>

#include "kiln/core/error.h"
#include "kiln/formats/dump_folder.h"
#include "kiln/formats/dump_writer.h"
#include "kiln/insitu/session.h"
#include "kiln/scenes/analytic_fields.h"

namespace kiln::scenes {
namespace fs = std::filesystem;

std::vector<View> starViews(int gridCells, int width, int height) {
  const double cell = 2.0 / gridCells;
  View oblique;
  oblique.id = 0;
  oblique.name = "star";
  oblique.camera.projection = Projection::Perspective;
  oblique.camera.eye = {1.6, -3.6, 1.5};
  oblique.camera.lookAt = {0, 0, 0};
  oblique.camera.up = {0, 0, 1};
  oblique.camera.verticalFovDegrees = 34;
  oblique.width = width;
  oblique.height = height;
  oblique.step = 0.5 * cell;
  oblique.opacityUnitLength = cell;
  oblique.background = {0.0f, 0.0f, 0.0f, 1.0f};

  View top = oblique;
  top.id = 1;
  top.name = "star-top";
  top.camera.projection = Projection::Orthographic;
  top.camera.eye = {0, 0, 3};
  top.camera.up = {0, 1, 0};
  top.camera.orthoHeight = 2.3;
  return {oblique, top};
}

std::vector<View> starViewGallery(int gridCells, int size) {
  std::vector<View> views = starViews(gridCells, size, size);
  // From the star's centre: the lon/lat band and both polar caps, through the
  // outer shells only (a near sphere hides the core), the paper's inside-out look.
  View band = views[0];
  band.id = 2;
  band.name = "star-lonlat";
  band.camera.projection = Projection::LonLat;
  band.camera.eye = {0, 0, 0};
  band.camera.lookAt = {1, 0, 0};
  band.camera.up = {0, 0, 1};
  band.width = 2 * size;
  band.height = size / 2;
  band.sphereClip = {{0, 0, 0}, 0.35, Box3::kInf};
  View north = band;
  north.id = 3;
  north.name = "star-north";
  north.camera.projection = Projection::NorthPole;
  north.width = north.height = size / 2;
  View south = north;
  south.id = 4;
  south.name = "star-south";
  south.camera.projection = Projection::SouthPole;
  // A hemisphere cut open, and a stereo pair.
  View cut = views[0];
  cut.id = 5;
  cut.name = "star-cut";
  cut.halfSpaces = {{{0, 1, 0}, {0, 0, 0}}};  // the half facing the camera removed
  const auto [left, right] = stereoPair(views[0], 0.25, 4.2, 2.5);
  View l = left, r = right;
  l.id = 6, r.id = 7;
  // Eight concentric shells seen from the centre, each its own layer with
  // alpha: the input of `kiln explore build` (the paper's shell sequences).
  View shells = band;
  shells.id = 8;
  shells.name = "star-shells";
  shells.sphereClip = {};
  for (int i = 0; i <= 8; ++i) shells.shellRadii.push_back(0.1 + 0.85 * i / 8);
  shells.outputPattern = "shells/{view}.layer{layer}.{dump}";
  for (View* v : {&band, &north, &south, &cut, &l, &r, &shells}) views.push_back(*v);
  return views;
}

void renderStarStep(const fs::path& dumpRoot, std::uint64_t dumpNumber, int gridCells, const AxisCuts& cuts,
                    const std::vector<View>& views, int threads, const formats::EncodeOptions& encode) {
  const StarField field{0.4 * static_cast<double>(dumpNumber)};
  const render::TransferFunction transfer = StarField::transferFunction();
  const render::GridFrame grid = unitCubeGrid(gridCells);
  const std::vector<BrickExtent> extents = decompose(cuts);
  constexpr int kGhost = 1;
  // A rerun with another split must not leave stale rank files in the step.
  std::filesystem::remove_all(formats::dumpStepFolder(dumpRoot, dumpNumber));
  // What each solver rank does in its time loop: its own session, its dump
  // encoded and written in the background while the next brick renders.
  std::vector<std::unique_ptr<insitu::Session>> ranks;
  for (std::size_t b = 0; b < extents.size(); ++b) {
    formats::DumpWriterOptions writer;
    writer.root = dumpRoot;
    writer.writerIndex = static_cast<std::uint32_t>(b);
    writer.writerCount = static_cast<std::uint32_t>(extents.size());
    writer.encode = encode;
    ranks.push_back(std::make_unique<insitu::Session>(std::make_unique<formats::DumpWriter>(writer),
                                                      insitu::SessionOptions{.threads = threads}));
    insitu::Session& session = *ranks.back();
    const SampledBrick sampled = sampleBrick(field, grid, extents[b], kGhost, static_cast<std::uint32_t>(b), transfer);
    session.beginDump(dumpNumber);
    for (const View& view : views) session.render(view, sampled.brick);
    if (const formats::WriteStatus s = session.endDump(); !s.ok()) throw IoError(s.error);
  }
  for (const auto& session : ranks)
    if (const formats::WriteStatus s = session->close(); !s.ok()) throw IoError(s.error);
}

}  // namespace kiln::scenes
