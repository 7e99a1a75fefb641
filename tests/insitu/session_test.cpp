// SPDX-License-Identifier: Apache-2.0
// The in-situ session: a step's render calls land in one dump (every layer,
// the renderer each view names); a failed call or an end without a begin is
// still handed over, and the file says why it holds nothing; a plugin's
// non-finite pixels are made transparent, counted and reported once.
#include "kiln_test.h"

#include <sched.h>

#include <limits>

#include "kiln/core/error.h"
#include "kiln/formats/dump.h"
#include "kiln/formats/dump_writer.h"
#include "kiln/insitu/session.h"
#include "kiln/render/renderer.h"
#include "kiln/scenes/analytic_fields.h"

namespace kiln::insitu {
namespace {

using kiln::testing::TempFolder;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

std::unique_ptr<formats::DumpSink> fileSink(const fs::path& root, bool background = true) {
  formats::DumpWriterOptions o;
  o.root = root;
  o.background = background;
  o.log = [](const std::string&) {};
  return std::make_unique<formats::DumpWriter>(o);
}

View shellView() {
  View v;
  v.name = "shells";
  v.width = v.height = 24;
  v.step = 0.05, v.opacityUnitLength = 0.05;
  v.shellRadii = {0.2, 0.5, 0.9};
  return v;
}

struct Star {
  render::TransferFunction transfer = scenes::StarField::transferFunction();
  scenes::SampledBrick sampled = scenes::sampleBrick(scenes::StarField{}, scenes::unitCubeGrid(16), {{0, 0, 0}, {16, 16, 16}},
                                                     1, 0, transfer);
};

TEST(Session, AStepsCallsLandInOneDumpWithEveryLayer) {
  TempFolder tmp;
  const Star star;
  Session s(fileSink(tmp.path()), {.threads = 1});
  s.beginDump(3);
  EXPECT_EQ(s.dumpNumber(), 3u);
  View plain;
  plain.id = 1;
  plain.width = plain.height = 16;
  s.render(shellView(), star.sampled.brick);
  s.render(plain, star.sampled.brick);
  ASSERT_TRUE(s.endDump().ok());
  ASSERT_TRUE(s.close().ok());
  const formats::DumpContents d = formats::readDumpFile(formats::dumpFilePath(tmp.path(), 3, 0));
  EXPECT_EQ(d.views.size(), 2u);
  ASSERT_EQ(d.partials.size(), 3u);  // two shell layers and the plain view
  EXPECT_EQ(d.partials[1].layer, 1u);
  EXPECT_FALSE(d.team) << "a file writer's complete step has no team record";
  EXPECT_GT(s.stats().samplesTaken, 0u);
  // The pixels are the renderer's own, layer by layer, to the dump's f16.
  const auto renderer = render::createRenderer("raycast");
  std::vector<PartialPlane> direct = renderer->renderLayers(star.sampled.brick, shellView(), {.threads = 1});
  direct.push_back(renderer->render(star.sampled.brick, plain, 0, {.threads = 1}));
  ASSERT_EQ(direct.size(), d.partials.size());
  float opaquest = 0;
  for (std::size_t i = 0; i < direct.size(); ++i) {
    EXPECT_EQ(d.partials[i].rect, direct[i].rect) << "partial " << i;
    ASSERT_EQ(d.partials[i].pixels.size(), direct[i].pixels.size()) << "partial " << i;
    for (std::size_t p = 0; p < direct[i].pixels.size(); ++p) {
      const PremultipliedRgba a = d.partials[i].pixels[p], b = direct[i].pixels[p];
      opaquest = std::max(opaquest, b.a);
      ASSERT_NEAR(a.a, b.a, 1e-3f) << "partial " << i << " pixel " << p;
      ASSERT_NEAR(a.r, b.r, 1e-3f) << "partial " << i << " pixel " << p;
    }
  }
  EXPECT_GT(opaquest, 0.1f) << "the star shows";
}

TEST(Session, ARefusedCallGoesOnAndTheStepRecordsTheViewsLoss) {
  TempFolder tmp;
  const Star star;
  Session s(fileSink(tmp.path(), false), {.threads = 1});
  s.beginDump(5);
  s.render(shellView(), star.sampled.brick);
  View changed = shellView();
  changed.step = 0.1;  // same id, different view
  KILN_EXPECT_THROW_WITH(s.render(changed, star.sampled.brick), InvalidArgument, HasSubstr("view 0 'shells' differs"));
  View unknown = shellView();
  unknown.id = 7, unknown.name = "odd", unknown.renderer = "pathtracer";
  KILN_EXPECT_THROW_WITH(s.render(unknown, star.sampled.brick), InvalidArgument,
                         HasSubstr("view 7 'odd': renderer 'pathtracer' is unknown"));
  View other = shellView();
  other.id = 4;
  s.render(other, star.sampled.brick);  // the session goes on
  const formats::WriteStatus ended = s.endDump();
  ASSERT_TRUE(ended.ok()) << ended.error;
  const formats::DumpContents d = formats::readDumpFile(formats::dumpFilePath(tmp.path(), 5, 0));
  EXPECT_EQ(d.partials.size(), 4u);
  ASSERT_TRUE(d.team);
  ASSERT_EQ(d.team->missing.size(), 2u);
  EXPECT_EQ(d.team->missing[0].view, 0u);
  EXPECT_THAT(d.team->missing[0].reason, HasSubstr("differs"));
  EXPECT_EQ(d.team->missing[1].view, 7u);
  EXPECT_TRUE(d.team->lacks(0));
  EXPECT_TRUE(d.team->lacks(7));
  EXPECT_FALSE(d.team->lacks(4));
}

TEST(Session, AnEndWithoutABeginStillHandsAStepOver) {
  TempFolder tmp;
  Session s(fileSink(tmp.path(), false), {.threads = 1});
  s.beginDump(1);
  ASSERT_TRUE(s.endDump().ok());
  EXPECT_THAT(s.endDump().error, HasSubstr("dump 2: the step was ended without being begun"));
  const formats::DumpContents d = formats::readDumpFile(formats::dumpFilePath(tmp.path(), 2, 0));
  ASSERT_TRUE(d.team);
  EXPECT_FALSE(d.team->complete());
  KILN_EXPECT_THROW_WITH(s.render(shellView(), Star().sampled.brick), InvalidArgument, HasSubstr("no dump step is open"));
}

TEST(Session, ThreadsZeroMeansTheCoresThisProcessMayUse) {
  // Bound to one core (as mpirun --bind-to core does), threads = 0 is 1
  // however many cores the machine has.
  cpu_set_t all, one;
  ASSERT_EQ(sched_getaffinity(0, sizeof all, &all), 0);
  CPU_ZERO(&one);
  for (int c = 0; c < CPU_SETSIZE; ++c)
    if (CPU_ISSET(c, &all)) {
      CPU_SET(c, &one);
      break;
    }
  ASSERT_EQ(sched_setaffinity(0, sizeof one, &one), 0);
  TempFolder tmp;
  const int bound = Session(fileSink(tmp.path())).threads();
  ASSERT_EQ(sched_setaffinity(0, sizeof all, &all), 0);
  EXPECT_EQ(bound, 1);
  EXPECT_EQ(Session(fileSink(tmp.path())).threads(), CPU_COUNT(&all));
}

// A plugin that emits a NaN and an out-of-range pixel in every partial.
class BrokenRenderer final : public render::Renderer {
 public:
  std::string_view name() const override { return "broken"; }

 protected:
  std::unique_ptr<render::PreparedBrick> prepareBrick(const render::Brick& b, const View& v, int) const override {
    return std::make_unique<render::PreparedBrick>(b, v);
  }
  void renderInto(const render::PreparedBrick&, std::uint32_t, const render::RenderOptions&, PartialPlane& p) const override {
    p.pixels[0] = {std::numeric_limits<float>::quiet_NaN(), 0, 0, 0.5f};
    if (p.pixels.size() > 1) p.pixels[1] = {0.9f, 0, 0, 0.5f};  // colour above alpha: not premultiplied
    if (p.pixels.size() > 2) p.pixels[2] = {0.25f, 0.25f, 0.25f, 0.5f};
  }
};

TEST(Session, APluginsNonFinitePixelsAreTransparentCountedAndReportedOnce) {
  TempFolder tmp;
  render::registerRenderer("broken", [] { return std::make_unique<BrokenRenderer>(); });
  const Star star;
  std::vector<std::string> lines;
  Session s(fileSink(tmp.path(), false), {.threads = 1, .log = [&](const std::string& l) { lines.push_back(l); }});
  View v;
  v.renderer = "broken";
  v.width = v.height = 16;
  for (std::uint64_t dump : {0u, 1u}) {
    s.beginDump(dump);
    s.render(v, star.sampled.brick);
    ASSERT_TRUE(s.endDump().ok());
  }
  EXPECT_EQ(s.stats().nonFinitePixels, 4u);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_THAT(lines[0], HasSubstr("2 non-finite or out-of-range pixels"));
  const formats::DumpContents d = formats::readDumpFile(formats::dumpFilePath(tmp.path(), 1, 0));
  ASSERT_FALSE(d.partials.empty());
  EXPECT_EQ(d.partials[0].pixels[0], PremultipliedRgba{});
  EXPECT_EQ(d.partials[0].pixels[1], PremultipliedRgba{});
  EXPECT_EQ(d.partials[0].pixels[2], (PremultipliedRgba{0.25f, 0.25f, 0.25f, 0.5f}));
}

}  // namespace
}  // namespace kiln::insitu
