// SPDX-License-Identifier: Apache-2.0
#include "kiln/scenes/reference_scene.h"

#include <algorithm>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "kiln/core/camera_rays.h"
#include "kiln/core/error.h"

namespace kiln::scenes {
namespace {

using nlohmann::json;

Vec3 vec3(const json& j) { return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()}; }

// Parses the scene text; `source` names it in errors.
ReferenceScene parseReferenceScene(std::istream& in, const std::string& source, double opacityScale) {
  const std::filesystem::path path = source;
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

}  // namespace

const char* builtinSceneName() { return "builtin:reference"; }

ReferenceScene loadReferenceScene(const std::filesystem::path& path, double opacityScale) {
  if (path.empty() || path == builtinSceneName()) {
    std::istringstream in{std::string(builtinReferenceSceneJson())};
    return parseReferenceScene(in, builtinSceneName(), opacityScale);
  }
  std::ifstream in(path);
  if (!in) throw IoError(fmt::format("{}: cannot open scene", path.string()));
  return parseReferenceScene(in, path.string(), opacityScale);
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

ScalarField referenceField(const std::string& name) {
  if (name == "ml") return marschnerLobb;
  if (name == "star") return referenceStar;
  throw InvalidArgument(fmt::format("reference volume '{}' is unknown; expected ml or star", name));
}

}  // namespace kiln::scenes
