// SPDX-License-Identifier: Apache-2.0
#include "kiln/scenes/reference_scene.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "kiln/core/camera_rays.h"
#include "kiln/core/error.h"

namespace kiln::scenes {
namespace {

using nlohmann::json;

// Scene files are read strictly: every value is checked for its type and
// shape, and an error names the key by its path ("camera.eye") and says what
// was expected. nlohmann's own conversions would truncate 64.5 to 64, and
// its messages name neither the key nor the file.
class SceneReader {
 public:
  explicit SceneReader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(std::string_view path, std::string_view what) const {
    if (path.empty()) throw InvalidArgument(fmt::format("{}: {}", source_, what));
    throw InvalidArgument(fmt::format("{}: {}: {}", source_, path, what));
  }

  const json& member(const json& object, std::string_view path, std::string_view key) const {
    if (!object.is_object()) fail(path, fmt::format("{}; expected an object", object.dump()));
    const auto it = object.find(key);
    if (it == object.end()) fail(join(path, key), "missing");
    return *it;
  }
  const json* optionalMember(const json& object, std::string_view key) const {
    const auto it = object.find(key);
    return it == object.end() ? nullptr : &*it;
  }

  double number(const json& v, std::string_view path) const {
    if (!v.is_number()) fail(path, fmt::format("{}; expected a number", v.dump()));
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(path, fmt::format("{}; expected a finite number", v.dump()));
    return d;
  }
  int integer(const json& v, std::string_view path) const {
    if (!v.is_number_integer() || v.get<std::int64_t>() < std::numeric_limits<int>::min() ||
        v.get<std::int64_t>() > std::numeric_limits<int>::max())
      fail(path, fmt::format("{}; expected a whole number", v.dump()));
    return v.get<int>();
  }
  std::string string(const json& v, std::string_view path) const {
    if (!v.is_string()) fail(path, fmt::format("{}; expected a string", v.dump()));
    return v.get<std::string>();
  }
  // An array of numbers, of `size` entries where size > 0.
  std::vector<double> numbers(const json& v, std::string_view path, std::size_t size = 0) const {
    if (!v.is_array() || (size > 0 && v.size() != size) || v.empty())
      fail(path, fmt::format("{}; expected an array of {} numbers", v.dump(), size > 0 ? std::to_string(size) : "1 or more"));
    std::vector<double> out;
    for (std::size_t i = 0; i < v.size(); ++i) out.push_back(number(v[i], fmt::format("{}[{}]", path, i)));
    return out;
  }
  Vec3 vec3(const json& v, std::string_view path) const {
    const std::vector<double> d = numbers(v, path, 3);
    return {d[0], d[1], d[2]};
  }

  static std::string join(std::string_view path, std::string_view key) {
    return path.empty() ? std::string(key) : fmt::format("{}.{}", path, key);
  }

 private:
  std::string source_;
};

void readVolumes(const SceneReader& r, const json& j, ReferenceScene& scene) {
  const json& volumes = r.member(j, "", "volumes");
  scene.cellsPerSide = r.integer(r.member(volumes, "volumes", "N"), "volumes.N");
  if (scene.cellsPerSide < 1) r.fail("volumes.N", fmt::format("{}; expected >= 1", scene.cellsPerSide));
  if (const json* dtype = r.optionalMember(volumes, "dtype")) scene.dtype = r.string(*dtype, "volumes.dtype");
  if (scene.dtype != "float32" && scene.dtype != "uint8")
    r.fail("volumes.dtype", fmt::format("'{}'; expected float32 or uint8", scene.dtype));
  const json& domain = r.member(volumes, "volumes", "domain");
  if (!domain.is_array() || domain.size() != 3)
    r.fail("volumes.domain", fmt::format("{}; expected [[x0, x1], [y0, y1], [z0, z1]]", domain.dump()));
  Vec3 lo, hi;
  for (int a = 0; a < 3; ++a) {
    const std::string path = fmt::format("volumes.domain[{}]", a);
    const std::vector<double> range = r.numbers(domain[static_cast<std::size_t>(a)], path, 2);
    if (!(range[0] < range[1])) r.fail(path, fmt::format("[{}, {}]; expected low < high", range[0], range[1]));
    lo[a] = range[0], hi[a] = range[1];
  }
  scene.grid.origin = lo;
  for (int a = 0; a < 3; ++a) scene.grid.cellSize[a] = (hi[a] - lo[a]) / scene.cellsPerSide;
}

void readImageAndCamera(const SceneReader& r, const json& j, ReferenceScene& scene) {
  const json& image = r.member(j, "", "image");
  scene.view.name = scene.name;
  scene.view.width = r.integer(r.member(image, "image", "width"), "image.width");
  scene.view.height = r.integer(r.member(image, "image", "height"), "image.height");
  if (const json* bg = r.optionalMember(image, "background")) {
    const std::vector<double> c = r.numbers(*bg, "image.background", 4);
    scene.view.background = {static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2]),
                             static_cast<float>(c[3])};
  }
  const json& camera = r.member(j, "", "camera");
  const std::string type = r.string(r.member(camera, "camera", "type"), "camera.type");
  const std::optional<Projection> projection = projectionFromString(type);
  if (!projection) r.fail("camera.type", fmt::format("'{}'; expected {}", type, projectionNames()));
  scene.view.camera.projection = *projection;
  if (type == "perspective")
    scene.view.camera.verticalFovDegrees = r.number(r.member(camera, "camera", "vfov_deg"), "camera.vfov_deg");
  if (type == "orthographic")
    scene.view.camera.orthoHeight = r.number(r.member(camera, "camera", "height"), "camera.height");
  scene.view.camera.eye = r.vec3(r.member(camera, "camera", "eye"), "camera.eye");
  scene.view.camera.lookAt = r.vec3(r.member(camera, "camera", "look_at"), "camera.look_at");
  scene.view.camera.up = r.vec3(r.member(camera, "camera", "up"), "camera.up");
}

// A transfer function's positions "f", checked to have one value each in `valuesKey`.
std::vector<double> pointPositions(const SceneReader& r, const json& points, std::string_view path,
                                   std::string_view valuesKey) {
  const std::string fPath = SceneReader::join(path, "f"), vPath = SceneReader::join(path, valuesKey);
  std::vector<double> positions = r.numbers(r.member(points, path, "f"), fPath);
  const json& values = r.member(points, path, valuesKey);
  if (!values.is_array() || values.size() != positions.size())
    r.fail(vPath, fmt::format("{}; expected an array of {} entries, one per position in {}",
                              values.is_array() ? fmt::format("{} {}", values.size(), values.size() == 1 ? "entry" : "entries") : values.dump(),
                              positions.size(), fPath));
  return positions;
}

render::TransferFunction readTransferFunction(const SceneReader& r, const json& j, double opacityScale) {
  const json& tf = r.member(j, "", "transfer_function");
  const json& color = r.member(tf, "transfer_function", "color");
  std::vector<double> f = pointPositions(r, color, "transfer_function.color", "rgb");
  std::vector<render::TransferFunction::ColorPoint> colorPoints;
  const json& rgb = color["rgb"];
  for (std::size_t i = 0; i < f.size(); ++i) {
    const Vec3 c = r.vec3(rgb[i], fmt::format("transfer_function.color.rgb[{}]", i));
    colorPoints.push_back({static_cast<float>(f[i]), static_cast<float>(c.x), static_cast<float>(c.y),
                           static_cast<float>(c.z)});
  }
  const json& opacity = r.member(tf, "transfer_function", "opacity");
  f = pointPositions(r, opacity, "transfer_function.opacity", "a");
  std::vector<render::TransferFunction::OpacityPoint> opacityPoints;
  for (std::size_t i = 0; i < f.size(); ++i) {
    const double a = r.number(opacity["a"][i], fmt::format("transfer_function.opacity.a[{}]", i));
    opacityPoints.push_back({static_cast<float>(f[i]), static_cast<float>(std::min(1.0, a * opacityScale))});
  }
  try {
    return render::TransferFunction(std::move(colorPoints), std::move(opacityPoints));
  } catch (const InvalidArgument& e) {
    r.fail("", e.what());  // it names the point: "transfer function: opacity point 1 ..."
  }
}

// Parses the scene text; `source` names it in errors.
ReferenceScene parseReferenceScene(std::istream& in, const std::string& source, double opacityScale) {
  if (!(opacityScale >= 0)) throw InvalidArgument(fmt::format("opacity scale {}; expected >= 0", opacityScale));
  const SceneReader r(source);
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error& e) {
    // e.what() reads "[json.exception.parse_error.101] parse error at line 1, column 12: ..."
    const std::string what = e.what();
    const std::size_t at = what.find("parse error");
    r.fail("JSON", at == std::string::npos ? what : what.substr(at));
  }
  if (!j.is_object()) r.fail("(top level)", "expected a JSON object");
  ReferenceScene scene;
  scene.name = std::filesystem::path(source).stem().string();
  if (const json* name = r.optionalMember(j, "name")) scene.name = r.string(*name, "name");
  readVolumes(r, j, scene);
  readImageAndCamera(r, j, scene);
  const json& integration = r.member(j, "", "integration");
  const double h = scene.grid.cellSize.x;
  scene.view.step = r.number(r.member(integration, "integration", "step_cells"), "integration.step_cells") * h;
  scene.view.opacityUnitLength = h;  // "opacity of a segment one cell long"
  scene.view.earlyTermination = 0.99;
  scene.transfer = readTransferFunction(r, j, opacityScale);
  try {
    validate(scene.view);
  } catch (const InvalidArgument& e) {
    r.fail("the scene's view", e.what());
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
