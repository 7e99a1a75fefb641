// SPDX-License-Identifier: Apache-2.0
// The error budget (View::maxError): a budgeted render stays within its
// budget of the converged render of the same cells while taking fewer
// samples, loosening the budget takes fewer still, the packets give the
// scalar loop's pixels, any split agrees with one brick within twice the
// budget (each brick chooses its own steps), and a budget the lattice step
// cannot reach is reported, not hidden.
#include "kiln_test.h"

#include <limits>

#include "kiln/core/error.h"

#include "kiln/finish/composite.h"
#include "kiln/finish/finish_span.h"
#include "kiln/formats/dump.h"
#include "kiln/scenes/analytic_fields.h"
#include "kiln/render/raycast.h"
#include "kiln/render/renderer.h"

namespace kiln::render {
using namespace kiln::scenes;
namespace {

constexpr int kGrid = 48;

// The star, thin (rays cross the whole volume), from outside.
View starView(double stepCells, double budget) {
  View v;
  v.camera.eye = {1.4, -3.2, 1.1};
  v.camera.lookAt = {0, 0, 0};
  v.camera.verticalFovDegrees = 35;
  v.width = 48;
  v.height = 40;
  v.step = stepCells * 2.0 / kGrid;
  v.opacityUnitLength = 2.0 / kGrid * 8;  // thin: an eighth of the scene's opacity per cell
  v.maxError = budget;
  v.precision = PixelPrecision::F32;
  return v;
}

struct Rendered {
  RgbaImage image;
  std::uint64_t samples = 0, overBudget = 0;
};

Rendered render(const View& view, const AxisCuts& cuts, bool packets = true,
                const ScalarField& field = StarField{1.3}) {
  const TransferFunction transfer = StarField::transferFunction();
  const auto renderer = createRaycastRenderer({.packets = packets});
  std::vector<PartialPlane> partials;
  Rendered r;
  const std::vector<BrickExtent> extents = decompose(cuts);
  for (std::size_t b = 0; b < extents.size(); ++b) {
    const SampledBrick sampled =
        sampleBrick(field, unitCubeGrid(kGrid), extents[b], 1, static_cast<std::uint32_t>(b), transfer);
    RenderStats stats;
    partials.push_back(renderer->render(sampled.brick, view, 0, {1, &stats}));
    r.samples += stats.samplesTaken, r.overBudget += stats.blocksOverBudget;
  }
  View composite = view;
  composite.background = {0, 0, 0, 0};
  r.image = finish::compositeView(composite, finish::MemoryFeed(partials));
  return r;
}

const AxisCuts kOne{{{0, kGrid}, {0, kGrid}, {0, kGrid}}};

TEST(ErrorBudget, StaysWithinItsBudgetWithFewerSamples) {
  const Rendered converged = render(starView(1.0 / 32, 0), kOne);
  const Rendered lattice = render(starView(0.25, 0), kOne);
  std::uint64_t previous = lattice.samples;
  for (double budget : {3e-3, 1e-2, 3e-2}) {
    const Rendered budgeted = render(starView(0.25, budget), kOne);
    ASSERT_EQ(budgeted.overBudget, 0u) << "budget " << budget << " is reachable at 1/4 cell";
    EXPECT_LE(kiln::testing::maxDifference(budgeted.image, converged.image), budget) << "budget " << budget;
    EXPECT_LT(budgeted.samples, previous) << "budget " << budget << ": a looser budget takes fewer samples";
    previous = budgeted.samples;
  }
  EXPECT_LT(previous, lattice.samples / 2) << "the loosest budget should at least halve the samples";
}

TEST(ErrorBudget, PacketsMatchTheScalarLoop) {
  View view = starView(0.25, 1e-2);
  EXPECT_LE(kiln::testing::maxDifference(render(view, kOne, true).image, render(view, kOne, false).image), 2e-4f);
  // Depth cueing fades each step by the depth of the sample standing for it (its middle).
  view.effects.depthCue = 0.9f, view.effects.cueNear = 2.5, view.effects.cueFar = 4.5;
  EXPECT_LE(kiln::testing::maxDifference(render(view, kOne, true).image, render(view, kOne, false).image), 2e-4f)
      << "depth-cued";
}

TEST(ErrorBudget, SplitsAgreeWithOneBrickWithinTwiceTheBudget) {
  const double budget = 1e-2;
  const View view = starView(0.25, budget);
  const RgbaImage one = render(view, kOne).image;
  for (const AxisCuts& cuts : {AxisCuts{evenCuts(kGrid, 2), evenCuts(kGrid, 3), evenCuts(kGrid, 1)},
                               AxisCuts{{{0, 5, 30, kGrid}, {0, 17, kGrid}, {0, 9, 26, kGrid}}}})
    EXPECT_LE(kiln::testing::maxDifference(one, render(view, cuts).image), 2 * budget);
}

// Uniform material: every block takes the longest steps, which are exact
// there (opacity correction for their length), so any split must give one
// brick's image and the unbudgeted one to rounding; a step running past its
// brick's last sample (taking a neighbour's samples twice) would show.
TEST(ErrorBudget, OnUniformMaterialLongStepsAreExactForEverySplit) {
  const ScalarField uniform = [](Vec3) { return 0.6f; };
  for (bool packets : {true, false}) {
    const RgbaImage plain = render(starView(0.25, 0), kOne, packets, uniform).image;
    const Rendered one = render(starView(0.25, 1e-3), kOne, packets, uniform);
    EXPECT_LE(kiln::testing::maxDifference(one.image, plain), 2e-5f);
    const AxisCuts ragged{{{0, 5, 30, kGrid}, {0, 17, kGrid}, {0, 9, 26, kGrid}}};
    EXPECT_LE(kiln::testing::maxDifference(render(starView(0.25, 1e-3), ragged, packets, uniform).image, plain), 2e-5f);
    EXPECT_LT(one.samples, render(starView(0.25, 0), kOne, packets, uniform).samples / 4) << "steps of 8 samples";
  }
}

TEST(ErrorBudget, ABudgetBelowTheLatticeStepsOwnErrorIsReported) {
  // Two cells per step and a budget of 1e-6: no block can meet it. The star
  // shrunk away from the volume's faces, so the blocks are reported for their
  // own step, not for the faces' first-sample offset.
  const ScalarField inner = [](Vec3 p) { return StarField{1.3}(1.5 * p); };
  const Rendered r = render(starView(2.0, 1e-6), kOne, true, inner);
  EXPECT_GT(r.overBudget, 0u);
  EXPECT_EQ(render(starView(2.0, 0), kOne).overBudget, 0u) << "no budget, nothing to report";
}

TEST(ErrorBudget, TravelsInTheViewRecordAndIsValidated) {
  View v = starView(0.25, 1e-3);
  EXPECT_NO_THROW(validate(v));
  formats::DumpContents c;
  c.views = {v};
  const formats::DumpContents back = formats::decodeDump(formats::encodeDump(c), "budget");
  ASSERT_EQ(back.views.size(), 1u);
  EXPECT_EQ(back.views[0].maxError, 1e-3);
  EXPECT_EQ(back.views[0], v);
  v.maxError = -1;
  KILN_EXPECT_THROW_WITH(validate(v), InvalidArgument,
                         ::testing::HasSubstr("error budget -1; expected 0 (none) or a positive finite error"));
  v.maxError = std::numeric_limits<double>::infinity();
  KILN_EXPECT_THROW_WITH(validate(v), InvalidArgument, ::testing::HasSubstr("error budget inf; expected 0 (none)"));
}

}  // namespace
}  // namespace kiln::render
