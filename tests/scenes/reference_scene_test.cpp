// SPDX-License-Identifier: Apache-2.0
// Scene files (the peers' scene.json format) are read as written, and every
// mistake in one is named by file and key.
#include <fstream>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

#include "kiln_test.h"

#include "kiln/core/error.h"
#include "kiln/scenes/reference_scene.h"

namespace kiln::scenes {
namespace {

using ::testing::HasSubstr;
using nlohmann::json;

TEST(ReferenceScene, TheBuiltinSceneReadsAsWritten) {
  const ReferenceScene scene = loadReferenceScene(builtinSceneName(), 0.05);
  const json j = json::parse(builtinReferenceSceneJson());
  EXPECT_EQ(scene.cellsPerSide, j["volumes"]["N"].get<int>());
  const double h = 2.0 / scene.cellsPerSide;
  EXPECT_DOUBLE_EQ(scene.grid.origin.x, -1.0);
  EXPECT_DOUBLE_EQ(scene.grid.cellSize.z, h);
  EXPECT_EQ(scene.view.width, j["image"]["width"].get<int>());
  EXPECT_EQ(scene.view.camera.projection, Projection::Perspective);
  EXPECT_DOUBLE_EQ(scene.view.camera.eye.y, j["camera"]["eye"][1].get<double>());
  EXPECT_DOUBLE_EQ(scene.view.step, j["integration"]["step_cells"].get<double>() * h);
  EXPECT_DOUBLE_EQ(scene.view.opacityUnitLength, h);
  // The last opacity point (0.6 at f = 1), scaled by the thin variant's 0.05.
  EXPECT_NEAR(scene.transfer.evaluate(1.0f).a, 0.6 * 0.05, 1e-7);
  EXPECT_NEAR(scene.transfer.evaluate(0.3f).a, 0.0, 1e-7);
}

struct SceneMistake {
  const char* what;
  json::json_pointer where;
  json value;  // null: the key is removed
  const char* expected;  // in the message, after the file's name
};

void PrintTo(const SceneMistake& m, std::ostream* os) { *os << m.what; }

class ReferenceSceneMistake : public ::testing::TestWithParam<SceneMistake> {};

TEST_P(ReferenceSceneMistake, IsNamedByFileAndKey) {
  const SceneMistake& m = GetParam();
  json j = json::parse(builtinReferenceSceneJson());
  if (m.value.is_null())
    j[m.where.parent_pointer()].erase(m.where.back());
  else
    j[m.where] = m.value;
  testing::TempFolder folder;
  const auto path = folder.path() / "scene.json";
  std::ofstream(path) << j.dump();
  KILN_EXPECT_THROW_WITH(loadReferenceScene(path), InvalidArgument, HasSubstr(path.string() + ": "),
                         HasSubstr(m.expected));
}

INSTANTIATE_TEST_SUITE_P(
    EachKind, ReferenceSceneMistake,
    ::testing::Values(
        // nlohmann would truncate these to 64 and 512 in silence.
        SceneMistake{"fractional N", "/volumes/N"_json_pointer, 64.5, "volumes.N: 64.5; expected a whole number"},
        SceneMistake{"fractional width", "/image/width"_json_pointer, 512.5, "image.width: 512.5; expected a whole number"},
        SceneMistake{"N as text", "/volumes/N"_json_pointer, "64", "volumes.N: \"64\"; expected a whole number"},
        SceneMistake{"N zero", "/volumes/N"_json_pointer, 0, "volumes.N: 0; expected >= 1"},
        SceneMistake{"inverted domain", "/volumes/domain/1"_json_pointer, json::array({1, -1}),
                     "volumes.domain[1]: [1, -1]; expected low < high"},
        SceneMistake{"two-axis domain", "/volumes/domain"_json_pointer, json::array({json::array({-1, 1})}),
                     "volumes.domain: [[-1,1]]; expected [[x0, x1], [y0, y1], [z0, z1]]"},
        SceneMistake{"unknown dtype", "/volumes/dtype"_json_pointer, "float64", "volumes.dtype: 'float64'; expected"},
        // An eye of four numbers used to be taken as its first three.
        SceneMistake{"eye of four", "/camera/eye"_json_pointer, json::array({0, 1, 2, 3}),
                     "camera.eye: [0,1,2,3]; expected an array of 3 numbers"},
        SceneMistake{"no eye", "/camera/eye"_json_pointer, nullptr, "camera.eye: missing"},
        SceneMistake{"camera of the wrong kind", "/camera"_json_pointer, json::array({1}), "camera: [1]; expected an object"},
        SceneMistake{"unknown camera", "/camera/type"_json_pointer, "fisheye", "camera.type: 'fisheye'; expected"},
        SceneMistake{"field of view as text", "/camera/vfov_deg"_json_pointer, "30", "camera.vfov_deg: \"30\"; expected a number"},
        SceneMistake{"background of three", "/image/background"_json_pointer, json::array({0, 0, 0}),
                     "image.background: [0,0,0]; expected an array of 4 numbers"},
        // Extra opacities used to be dropped in silence.
        SceneMistake{"opacities longer than positions", "/transfer_function/opacity/a"_json_pointer,
                     json::array({0, 0, 0.6, 0.9}), "transfer_function.opacity.a: 4 entries; expected an array of 3"},
        SceneMistake{"colours shorter than positions", "/transfer_function/color/rgb"_json_pointer,
                     json::array({json::array({0, 0, 0.5})}), "transfer_function.color.rgb: 1 entry; expected an array of 2"},
        SceneMistake{"an opacity as text", "/transfer_function/opacity/a/1"_json_pointer, "x",
                     "transfer_function.opacity.a[1]: \"x\"; expected a number"},
        SceneMistake{"an opacity below 0", "/transfer_function/opacity/a/1"_json_pointer, -1,
                     "transfer function: opacity point 1"},
        SceneMistake{"no step", "/integration/step_cells"_json_pointer, nullptr, "integration.step_cells: missing"},
        SceneMistake{"step zero", "/integration/step_cells"_json_pointer, 0, "the scene's view: view 0"}));

TEST(ReferenceScene, TextThatIsNotAJsonObjectIsNamed) {
  testing::TempFolder folder;
  const auto path = folder.path() / "scene.json";
  std::ofstream(path) << "{\"name\": 1,,}";
  KILN_EXPECT_THROW_WITH(loadReferenceScene(path), InvalidArgument, HasSubstr(path.string() + ": JSON: parse error at line 1"));
  std::ofstream(path) << "[1]";
  KILN_EXPECT_THROW_WITH(loadReferenceScene(path), InvalidArgument, HasSubstr("expected a JSON object"));
  KILN_EXPECT_THROW_WITH(loadReferenceScene(folder.path() / "absent.json"), IoError, HasSubstr("absent.json: cannot open scene"));
}

}  // namespace
}  // namespace kiln::scenes
