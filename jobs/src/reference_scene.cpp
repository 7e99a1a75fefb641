// SPDX-License-Identifier: Apache-2.0
#include "kiln/jobs/reference_scene.h"

#include <algorithm>
#include <chrono>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "kiln/core/error.h"
#include "kiln/finish/finish_span.h"
#include "kiln/formats/dump.h"
#include "kiln/formats/image_io.h"
#include "kiln/jobs/decomposition.h"
#include "kiln/core/camera_rays.h"
#include "kiln/render/renderer.h"

namespace kiln::jobs {
namespace {

using nlohmann::json;

Vec3 vec3(const json& j) { return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()}; }

}  // namespace

ReferenceScene loadReferenceScene(const std::filesystem::path& path, double opacityScale) {
  std::ifstream in(path);
  if (!in) throw IoError(fmt::format("{}: cannot open scene", path.string()));
  if (!(opacityScale >= 0)) throw InvalidArgument(fmt::format("opacity scale {}; expected >= 0", opacityScale));
  ReferenceScene scene;
  const char* key = "(top level)";
  try {
    const json j = json::parse(in);
    key = "name";
    scene.name = j.value("name", path.stem().string());
    key = "volumes";
    const json& volumes = j.at("volumes");
    scene.cellsPerSide = volumes.at("N").get<int>();
    scene.dtype = volumes.value("dtype", std::string("float32"));
    if (scene.dtype != "float32" && scene.dtype != "uint8")
      throw InvalidArgument(fmt::format("dtype '{}'; expected float32 or uint8", scene.dtype));
    if (scene.cellsPerSide < 1) throw InvalidArgument("N must be positive");
    const json& domain = volumes.at("domain");
    Vec3 lo{domain.at(0).at(0).get<double>(), domain.at(1).at(0).get<double>(), domain.at(2).at(0).get<double>()};
    Vec3 hi{domain.at(0).at(1).get<double>(), domain.at(1).at(1).get<double>(), domain.at(2).at(1).get<double>()};
    scene.grid.origin = lo;
    for (int a = 0; a < 3; ++a) scene.grid.cellSize[a] = (hi[a] - lo[a]) / scene.cellsPerSide;
    const double h = scene.grid.cellSize.x;

    key = "image";
    const json& image = j.at("image");
    scene.view.name = scene.name;
    scene.view.width = image.at("width").get<int>();
    scene.view.height = image.at("height").get<int>();
    if (image.contains("background")) {
      const json& bg = image.at("background");
      scene.view.background = {bg.at(0).get<float>(), bg.at(1).get<float>(), bg.at(2).get<float>(), bg.at(3).get<float>()};
    }
    key = "camera";
    const json& camera = j.at("camera");
    const std::string type = camera.at("type").get<std::string>();
    const std::optional<Projection> projection = projectionFromString(type);
    if (!projection) throw InvalidArgument(fmt::format("camera type '{}'; expected {}", type, projectionNames()));
    scene.view.camera.projection = *projection;
    if (type == "perspective") scene.view.camera.verticalFovDegrees = camera.at("vfov_deg").get<double>();
    if (type == "orthographic") scene.view.camera.orthoHeight = camera.at("height").get<double>();
    scene.view.camera.eye = vec3(camera.at("eye"));
    scene.view.camera.lookAt = vec3(camera.at("look_at"));
    scene.view.camera.up = vec3(camera.at("up"));

    key = "integration";
    const json& integration = j.at("integration");
    scene.view.step = integration.at("step_cells").get<double>() * h;
    scene.view.opacityUnitLength = h;  // "opacity of a segment one cell long"
    scene.view.earlyTermination = 0.99;

    key = "transfer_function";
    const json& tf = j.at("transfer_function");
    const json& color = tf.at("color");
    std::vector<render::TransferFunction::ColorPoint> colorPoints;
    for (std::size_t i = 0; i < color.at("f").size(); ++i) {
      const json& rgb = color.at("rgb").at(i);
      colorPoints.push_back({color.at("f").at(i).get<float>(), rgb.at(0).get<float>(), rgb.at(1).get<float>(),
                             rgb.at(2).get<float>()});
    }
    const json& opacity = tf.at("opacity");
    std::vector<render::TransferFunction::OpacityPoint> opacityPoints;
    for (std::size_t i = 0; i < opacity.at("f").size(); ++i)
      opacityPoints.push_back({opacity.at("f").at(i).get<float>(),
                               static_cast<float>(std::min(1.0, opacity.at("a").at(i).get<double>() * opacityScale))});
    scene.transfer = render::TransferFunction(std::move(colorPoints), std::move(opacityPoints));
    validate(scene.view);
  } catch (const json::exception& e) {
    throw InvalidArgument(fmt::format("{}: {}: {}", path.string(), key, e.what()));
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(fmt::format("{}: {}: {}", path.string(), key, e.what()));
  }
  return scene;
}

double nominalSamples(const View& view, const Box3& box) {
  const CameraRays rays(view);
  double length = 0;
  for (int y = 0; y < view.height; ++y)
    for (int x = 0; x < view.width; ++x) {
      double t0, t1;
      if (intersect(rays.throughPixel(x, y), box, t0, t1)) length += std::max(0.0, t1 - std::max(t0, 0.0));
    }
  return length / view.step;
}

SceneRenderSummary renderScene(const SceneRenderOptions& o) {
  const ReferenceScene scene = loadReferenceScene(o.scene, o.opacityScale);
  const int n = scene.cellsPerSide;
  const std::size_t cells = static_cast<std::size_t>(n) * n * n;
  // The volume: analytic, or a raw little-endian file in the scene's layout ([z][y][x], x fastest).
  std::vector<float> volume;
  std::vector<std::uint8_t> bytes;
  ScalarField field;
  if (o.volume == "ml" || o.volume == "star") {
    field = referenceField(o.volume);
  } else {
    std::ifstream raw(o.volume, std::ios::binary | std::ios::ate);
    if (!raw) throw IoError(fmt::format("{}: cannot open volume", o.volume));
    const std::size_t element = scene.dtype == "uint8" ? 1 : 4;
    const auto size = static_cast<std::size_t>(raw.tellg());
    if (size != cells * element)
      throw InvalidArgument(fmt::format("{}: {} bytes; the scene's {}^3 {} volume needs {}", o.volume, size, n, scene.dtype,
                                        cells * element));
    raw.seekg(0);
    if (element == 1) {
      bytes.resize(cells);
      raw.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(cells));
    } else {
      volume.resize(cells);
      raw.read(reinterpret_cast<char*>(volume.data()), static_cast<std::streamsize>(cells * 4));
    }
    if (!raw) throw IoError(fmt::format("{}: read failed", o.volume));
  }
  // Cell value at (i, j, k), clamped to the volume (ghosts repeat the edge).
  const auto at = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    i = std::clamp<std::int64_t>(i, 0, n - 1), j = std::clamp<std::int64_t>(j, 0, n - 1), k = std::clamp<std::int64_t>(k, 0, n - 1);
    const std::size_t index = static_cast<std::size_t>(i + n * (j + static_cast<std::int64_t>(n) * k));
    return bytes.empty() ? volume[index] : static_cast<float>(bytes[index]);
  };

  const auto extents = decompose({evenCuts(n, o.bricks[0]), evenCuts(n, o.bricks[1]), evenCuts(n, o.bricks[2])});
  const render::ColorTable table = render::bakeColorTable(scene.transfer);
  struct Held {
    std::vector<float> floats;
    std::vector<std::uint8_t> bytes;
    render::Brick brick;
  };
  std::vector<Held> bricks(extents.size());
  for (std::size_t b = 0; b < extents.size(); ++b) {
    Held& h = bricks[b];
    const BrickExtent& e = extents[b];
    if (field) {
      h.floats = sampleCells(field, scene.grid, e, 1);
    } else {
      const std::int64_t nx = e.size[0] + 2, ny = e.size[1] + 2, nz = e.size[2] + 2;
      for (std::int64_t k = 0; k < nz; ++k)
        for (std::int64_t j = 0; j < ny; ++j)
          for (std::int64_t i = 0; i < nx; ++i) {
            const float v = at(e.origin[0] + i - 1, e.origin[1] + j - 1, e.origin[2] + k - 1);
            if (bytes.empty()) h.floats.push_back(v);
            else h.bytes.push_back(static_cast<std::uint8_t>(v));
          }
    }
    h.brick.id = static_cast<std::uint32_t>(b);
    if (h.bytes.empty()) h.brick.cells = render::Float32Cells{h.floats.data(), 0.0f, 1.0f, &scene.transfer};
    else h.brick.cells = render::ScaledByteCells{h.bytes.data(), &table};
    h.brick.size = e.size;
    h.brick.ghostWidth = 1;
    h.brick.cellOrigin = e.origin;
    h.brick.grid = scene.grid;
  }

  const auto renderer = render::createRenderer(scene.view.renderer);
  SceneRenderSummary s;
  s.nominalSamples = nominalSamples(scene.view, {scene.grid.origin, scene.grid.origin + static_cast<double>(n) * scene.grid.cellSize});
  std::vector<PartialPlane> partials;
  s.bestSeconds = 1e300;
  for (int run = 0; run < std::max(1, o.repeat); ++run) {
    partials.clear();
    render::RenderStats stats;
    const auto t0 = std::chrono::steady_clock::now();
    for (const Held& h : bricks) partials.push_back(renderer->render({h.brick, scene.view, o.threads, 0, &stats}));
    s.bestSeconds = std::min(s.bestSeconds, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    s.samplesTaken = stats.samplesTaken;
    ++s.runs;
  }
  if (!o.dumpRoot.empty())
    for (std::size_t b = 0; b < partials.size(); ++b) {
      formats::DumpContents dump;
      dump.header = {0, static_cast<std::uint32_t>(b), static_cast<std::uint32_t>(partials.size())};
      dump.views = {scene.view};
      dump.partials = {partials[b]};
      formats::writeDumpFile(formats::dumpFilePath(o.dumpRoot, 0, static_cast<std::uint32_t>(b)), dump);
    }
  if (!o.image.empty()) formats::writeImage(o.image, finish::finishView(scene.view, partials));
  return s;
}

ScalarField referenceField(const std::string& name) {
  if (name == "ml") return marschnerLobb;
  if (name == "star") return referenceStar;
  throw InvalidArgument(fmt::format("reference volume '{}' is unknown; expected ml or star", name));
}

}  // namespace kiln::jobs
