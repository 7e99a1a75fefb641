// SPDX-License-Identifier: Apache-2.0
// The views TOML: accuracy, effects and output patterns are read, unknown
// keys are reported, wrong values and values of the wrong type name the key;
// a colour map file's mistakes name its line.
#include "kiln_test.h"

#include <fstream>

#include "kiln/core/error.h"
#include "kiln/formats/colormap_file.h"
#include "kiln/formats/views_file.h"

namespace kiln::formats {
namespace {

using kiln::testing::TempFolder;
using ::testing::AllOf;
using ::testing::HasSubstr;

TEST(ViewsFile, CarriesAccuracyEffectsAndOutputPatterns) {
  TempFolder tmp;
  const std::filesystem::path file = tmp.path() / "views.toml";
  {
    std::ofstream out(file);
    out << "[[view]]\nname = \"shaded\"\nreconstruction = \"cubic-bspline\"\nopacity_correction = false\n"
           "output = \"frames/{view}.{dump}\"\n"
           "effects = {shading = true, light = [1, 0, 1], depth_cue = 0.5, mip = false, highlight = 0.01}\n"
           "[[view]]\nname = \"mip\"\nintegration = \"pre-integrated\"\nerror = 1e-3\neffects = {mip = true, sparkle = 1}\n";
  }
  std::vector<std::string> warnings;
  const Box3 domain{{0, 0, 0}, {10, 10, 5}};
  const std::vector<View> views =
      loadViews(file, domain, 0.5, 64, 48, [&](const std::string& w) { warnings.push_back(w); });
  ASSERT_EQ(views.size(), 2u);
  const View& v = views[0];
  EXPECT_EQ(v.reconstruction, Reconstruction::CubicBSpline);
  EXPECT_FALSE(v.opacityCorrection);
  EXPECT_EQ(v.outputPattern, "frames/{view}.{dump}");
  EXPECT_TRUE(v.effects.shading);
  EXPECT_FALSE(v.effects.headlight);
  EXPECT_EQ(v.effects.lightDirection, (Vec3{1, 0, 1}));
  EXPECT_FLOAT_EQ(v.effects.depthCue, 0.5f);
  EXPECT_LT(v.effects.cueNear, v.effects.cueFar);
  EXPECT_DOUBLE_EQ(v.effects.highlightWidth, 0.1);  // a fraction of the largest side
  EXPECT_TRUE(views[1].effects.maximumIntensity);
  EXPECT_EQ(views[1].integration, Integration::PreIntegrated);
  EXPECT_EQ(views[1].maxError, 1e-3);
  EXPECT_EQ(views[0].maxError, 0.0);
  EXPECT_EQ(views[0].integration, Integration::PointSampled);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_THAT(warnings[0], HasSubstr("unknown key 'sparkle'"));
  {
    std::ofstream out(file);
    out << "[[view]]\nname = \"x\"\nreconstruction = \"sinc\"\n";
  }
  KILN_EXPECT_THROW_WITH(loadViews(file, domain, 0.5, 64, 48, [](const std::string&) {}), InvalidArgument,
                         HasSubstr("reconstruction 'sinc'"));
}

// A value of the wrong type is an error naming the view, the key and the
// value (it used to fall back to the default without a word); the right
// types, integers where numbers are asked for included, are read.
TEST(ViewsFile, AValueOfTheWrongTypeIsAnErrorNamingItsKey) {
  TempFolder tmp;
  const std::filesystem::path file = tmp.path() / "views.toml";
  const Box3 domain{{0, 0, 0}, {10, 10, 5}};
  const auto load = [&](const std::string& line) {
    {
      std::ofstream out(file);
      out << "[[view]]\nname = \"v\"\n" << line << "\n";
    }
    return loadViews(file, domain, 0.5, 64, 48, [](const std::string&) {});
  };
  const std::pair<const char*, const char*> wrong[] = {
      {"width = \"64\"", "view 0 'v': width = '64'; expected a whole number of pixels"},
      {"height = 48.5", "height = 48.5; expected a whole number"},
      {"width = 10000000000", "width = 10000000000; expected 1..65536 pixels"},  // not cut to 32 bits first
      {"fov = \"30\"", "fov = '30'; expected a number"},
      {"fov = true", "fov = true; expected a number"},
      {"up = [0, 0]", "up = [ 0, 0 ]; expected three numbers"},
      {"background = [1, \"x\", 0]", "background = [ 1, 'x', 0 ]; expected three numbers"},
      {"eye = [0, true, 1]", "eye: element 1 is not a number"},
      {"shells = [\"a\", 0.5]", "shells = [ 'a', 0.5 ]; expected radii"},
      {"opacity_correction = 1", "opacity_correction = 1; expected true or false"},
      {"integration = 2", "integration = 2; expected a string"},
      {"effects = 3", "effects = 3; expected a table"},
      {"effects = {shading = \"yes\"}", "effects: shading = 'yes'; expected true or false"},
      {"effects = {light = [1, 2]}", "effects: light = [ 1, 2 ]; expected three numbers"},
      {"sphere = {centre = [0.5, 0.5, 0.5], inner = \"r\"}", "sphere: inner = 'r'; expected a number"},
      {"half_spaces = [{normal = [0, 1], point = [0, 0, 0]}]", "half_spaces[0]: normal = [ 0, 1 ]; expected three"},
      {"half_spaces = {normal = [0, 0, 1], point = [0, 0, 0]}", "half_spaces = { normal"},  // a table, not a list
      {"sphere = 3", "sphere = 3; expected a table {centre, inner, outer}"},
      {"sphere = [0.5, 0.5, 0.5]", "sphere = [ 0.5, 0.5, 0.5 ]; expected a table"},
  };
  for (const auto& [line, message] : wrong)
    KILN_EXPECT_THROW_WITH(load(line), InvalidArgument, AllOf(HasSubstr(file.string()), HasSubstr(message))) << line;
  const View v = load("fov = 25\nwidth = 100\nup = [0, 1, 0]\nbackground = [1, 0, 0]\nshells = [0.1, 1]\nerror = 1")[0];
  EXPECT_EQ(v.camera.verticalFovDegrees, 25);
  EXPECT_EQ(v.width, 100);
  EXPECT_EQ(v.camera.up, (Vec3{0, 1, 0}));
  EXPECT_EQ(v.background.r, 1.0f);
  EXPECT_EQ(v.shellRadii, (std::vector<double>{1.0, 10.0}));  // fractions of the largest side
  EXPECT_EQ(v.maxError, 1.0);
}

// Two views of one name would write the same images, the second over the
// first: refused. Keys nobody reads, at the top, in a sphere or a half
// space, are reported by where they are.
TEST(ViewsFile, ViewsOfOneNameAreRefusedAndEveryUnknownKeyIsReported) {
  TempFolder tmp;
  const std::filesystem::path file = tmp.path() / "views.toml";
  const Box3 domain{{0, 0, 0}, {10, 10, 5}};
  std::ofstream(file) << "[[view]]\nname = \"a\"\n[[view]]\nname = \"b\"\n[[view]]\nname = \"a\"\n";
  KILN_EXPECT_THROW_WITH(loadViews(file, domain, 0.5, 64, 48, [](const std::string&) {}), InvalidArgument,
                         HasSubstr(file.string() + ": views 0 and 2 are both named 'a'; expected names that differ"));
  std::ofstream(file) << "colour = 1\n[[view]]\nname = \"a\"\n"
                         "sphere = {centre = [0.5, 0.5, 0.5], outer = 0.4, radius = 1}\n"
                         "half_spaces = [{normal = [0, 0, 1], point = [0.5, 0.5, 0.5], side = 1}]\n";
  std::vector<std::string> warnings;
  const std::vector<View> views = loadViews(file, domain, 0.5, 64, 48, [&](const std::string& w) { warnings.push_back(w); });
  ASSERT_EQ(views.size(), 1u);
  EXPECT_DOUBLE_EQ(views[0].sphereClip.outerRadius, 4.0);
  ASSERT_EQ(views[0].halfSpaces.size(), 1u);
  EXPECT_THAT(warnings, ::testing::UnorderedElementsAre(
                            AllOf(HasSubstr(file.string() + ": unknown key 'colour'")),
                            HasSubstr("view 0 'a': sphere: unknown key 'radius'"),
                            HasSubstr("view 0 'a': half_spaces[0]: unknown key 'side'")));
}

// The frame a views file is read in, and the file itself: a missing file
// is an I/O error (it was reported as toml++'s parse error, an invalid
// argument), a NaN cell or an empty domain is named before the file is read.
TEST(ViewsFile, AMissingFileOrABadFrameIsNamed) {
  TempFolder tmp;
  const std::filesystem::path file = tmp.path() / "views.toml";
  const auto quiet = [](const std::string&) {};
  const Box3 domain{{0, 0, 0}, {10, 10, 5}};
  KILN_EXPECT_THROW_WITH(loadViews(file, domain, 0.5, 64, 48, quiet), IoError,
                         HasSubstr(file.string() + ": cannot open views file: No such file"));
  std::ofstream(file) << "[[view]]\nname = \"v\"\n";
  KILN_EXPECT_THROW_WITH(loadViews(file, domain, std::nan(""), 64, 48, quiet), InvalidArgument,
                         HasSubstr("cell size nan; expected a positive finite length"));
  KILN_EXPECT_THROW_WITH(loadViews(file, domain, 0, 64, 48, quiet), InvalidArgument, HasSubstr("cell size 0"));
  const Box3 flat{{0, 0, 0}, {10, 0, 5}};
  KILN_EXPECT_THROW_WITH(loadViews(file, flat, 0.5, 64, 48, quiet), InvalidArgument,
                         HasSubstr("domain along axis 1 is [0, 0]; expected finite low < high"));
  EXPECT_EQ(loadViews(file, domain, 0.5, 64, 48, quiet).size(), 1u);
}

// A colour map file's mistakes name the file and the line: a field that is
// not a number (it used to end the line there in silence), a count of
// numbers that fits neither form, a colour or opacity outside [0, 1],
// positions out of order.
TEST(ColormapFile, ItsMistakesNameTheFileAndLine) {
  TempFolder tmp;
  const std::filesystem::path table = tmp.path() / "map.txt";
  const std::pair<const char*, const char*> wrong[] = {
      {"0 1 0 0\n1 0 0 x\n", ":2: 'x' is not a number"},
      {"# comment\n\n0 1 0 0 0 0\n", ":3: 6 numbers; expected"},
      {"0 1 0\n1 0 0 1\n", ":1: 3 numbers; expected 'f r g b [a]'"},
      {"0 1 0 0\n0.5 2 0 0\n1 0 0 1\n", ":2: colour 2 is outside [0, 1]"},
      {"0 1 0 0 0\n1 1 0 0 1.5\n", ":2: opacity 1.5 is outside [0, 1]"},
      {"1 1 0 0\n0 0 0 1\n", "map.txt: transfer function: color point 1 has f 0 < 1"},
      {"# nothing\n", "map.txt: no colours"},
      {"0 1 0 0 1\n0.5 0 1 0\n1 0 0 1 1\n", ":2: has no opacity but line 1 has one; expected every line with one"},
      {"# r g b\n1 0 0\n0 1 0 0 1\n", ":3: 5 numbers; expected 'r g b [a]' (a colour table)"},
  };
  for (const auto& [text, message] : wrong) {
    { std::ofstream(table) << text; }
    KILN_EXPECT_THROW_WITH(readColormapFile(table, 0.5), InvalidArgument, HasSubstr(message)) << text;
  }
  { std::ofstream(table) << "0 1 0 0  # red, opacity from the default ramp\n1 0 0 1\n"; }
  const render::TransferFunction ramp = readColormapFile(table, 0.5);
  ASSERT_EQ(ramp.colorPoints().size(), 2u);
  EXPECT_EQ(ramp.colorPoints()[1].f, 1.0f);
  EXPECT_EQ(ramp.colorPoints()[1].b, 1.0f);
  ASSERT_EQ(ramp.opacityPoints().size(), 2u);
  EXPECT_EQ(ramp.opacityPoints()[1].a, 0.5f);
}

// 256 lines of four numbers are 'r g b a' (a colour table) or 'f r g b'
// (colours at positions): where the first column rises from 0 to 1 as
// positions do, the file must say which; otherwise it is a table.
TEST(ColormapFile, TwoHundredFiftySixLinesOfFourNumbersAreReadAsTheFileSays) {
  TempFolder tmp;
  const std::filesystem::path file = tmp.path() / "map.txt";
  const auto write = [&](const char* header, bool rising) {
    std::ofstream out(file);
    out << header;
    for (int i = 0; i < 256; ++i) out << (rising ? i / 255.0 : 0.5) << " 0.25 " << (i % 2) << " 1\n";
  };
  write("", true);
  KILN_EXPECT_THROW_WITH(readColormapFile(file, 0.5), InvalidArgument,
                         HasSubstr("map.txt: 256 lines of four numbers whose first rises from 0 to 1 read as 'r g b a' "
                                   "or as 'f r g b'; expected a comment line"));
  write("# f r g b\n", true);
  const render::TransferFunction positioned = readColormapFile(file, 0.5);
  ASSERT_EQ(positioned.colorPoints().size(), 256u);
  EXPECT_FLOAT_EQ(positioned.colorPoints()[255].f, 1.0f);
  EXPECT_EQ(positioned.colorPoints()[255].r, 0.25f);
  EXPECT_EQ(positioned.colorPoints()[255].b, 1.0f);
  EXPECT_EQ(positioned.opacityPoints().size(), 2u);  // no opacity column: the default ramp
  write("# r g b a\n", true);
  const render::TransferFunction declared = readColormapFile(file, 0.5);
  EXPECT_EQ(declared.colorPoints()[255].g, 0.25f);
  EXPECT_EQ(declared.opacityPoints().size(), 256u);
  write("", false);  // a first column that stays put cannot be positions
  const render::TransferFunction table = readColormapFile(file, 0.5);
  ASSERT_EQ(table.colorPoints().size(), 256u);
  EXPECT_FLOAT_EQ(table.colorPoints()[51].f, 0.2f);
  EXPECT_EQ(table.colorPoints()[51].r, 0.5f);
  EXPECT_EQ(table.colorPoints()[51].b, 1.0f);
  EXPECT_EQ(table.opacityPoints()[51].a, 1.0f);
}

}  // namespace
}  // namespace kiln::formats
