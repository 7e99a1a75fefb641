// SPDX-License-Identifier: Apache-2.0
// The views TOML: accuracy, effects and output patterns are read, unknown
// keys are reported, wrong values name the key.
#include "kiln_test.h"

#include <fstream>

#include "kiln/core/error.h"
#include "kiln/formats/views_file.h"

namespace kiln::formats {
namespace {

using kiln::testing::TempFolder;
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

}  // namespace
}  // namespace kiln::formats
