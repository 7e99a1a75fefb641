// SPDX-License-Identifier: Apache-2.0
// What the C API's API-2 additions render, read back from the dumps they
// write: an older (smaller) struct renders as the full one with defaults;
// double cells as floats; a brick handed over without ghosts (ghost
// exchange) as one that holds them; node-centred and stretched bricks as
// the renderer's own; views read from a views file carry their fields;
// every View knob reaches the renderer (effects change the pixels).
#include "kiln_test.h"

#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>

#include "kiln.h"
#include "kiln/formats/dump_folder.h"
#include "kiln/formats/dump_reader.h"
#include "kiln/formats/partial_record.h"

namespace {

using kiln::testing::TempFolder;
using ::testing::HasSubstr;

constexpr int kCells = 8;
constexpr int kWithGhosts = kCells + 2;

kiln_view baseView() {
  kiln_view v;
  kiln_view_defaults(&v);
  v.width = 24;
  v.height = 20;
  v.eye[0] = 1.9, v.eye[1] = -1.4, v.eye[2] = 1.5;
  v.look_at[0] = 0.5, v.look_at[1] = 0.5, v.look_at[2] = 0.5;
  v.step = 0.5 / kCells;
  v.opacity_unit_length = 1.0 / kCells;
  v.precision = KILN_PRECISION_F32;
  v.background[3] = 0;
  return v;
}

kiln_brick baseBrick() {
  kiln_brick b;
  kiln_brick_defaults(&b);
  for (int a = 0; a < 3; ++a) b.size[a] = kCells, b.cell_size[a] = 1.0 / kCells;
  return b;
}

// The field at array index (i, j, k) of an array with `ghosts` layers, clamped into the grid.
double field(int i, int j, int k, int ghosts) {
  const auto c = [&](int v) { return (std::clamp(v - ghosts, 0, kCells - 1) + 0.5) / kCells; };
  const double x = c(i), y = c(j), z = c(k);
  return 0.2 + 0.6 * std::exp(-5 * ((x - 0.5) * (x - 0.5) + (y - 0.45) * (y - 0.45) + (z - 0.55) * (z - 0.55)));
}

template <class T>
std::vector<T> cells(int ghosts) {
  const int n = kCells + 2 * ghosts;
  std::vector<T> v;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) v.push_back(static_cast<T>(field(i, j, k, ghosts)));
  return v;
}

const float kPoints[15] = {0, 0.1f, 0.3f, 0.9f, 0.05f, 0.5f, 0.9f, 0.8f, 0.2f, 0.4f, 1, 1, 0.3f, 0.1f, 0.9f};

// One session, one step, one render call per view; the partials read back per view id.
class OneStep {
 public:
  OneStep() {
    EXPECT_EQ(kiln_open(&session_, tmp_.path().c_str(), 0, 1, 1), KILN_OK) << kiln_last_error();
    EXPECT_EQ(kiln_begin_dump(session_, 1), KILN_OK);
  }
  ~OneStep() { kiln_close(session_); }
  kiln_session* session() { return session_; }
  // Ends the step, closes the session and returns the step's file.
  std::filesystem::path end() {
    EXPECT_EQ(kiln_end_dump(session_), KILN_OK) << kiln_last_error();
    EXPECT_EQ(kiln_close(session_), KILN_OK) << kiln_last_error();
    session_ = nullptr;
    return tmp_.path() / "dump.000001" / "rank.000000.kiln";
  }
  // Ends the step and returns the pixels of each view id.
  std::map<std::uint32_t, std::vector<kiln::PremultipliedRgba>> finish() {
    const kiln::formats::DumpReader reader(end());
    std::map<std::uint32_t, std::vector<kiln::PremultipliedRgba>> out;
    for (const kiln::View& v : reader.views()) {
      const std::vector<kiln::PartialPlane> partials = reader.readPartials(v.id);
      EXPECT_EQ(partials.size(), 1u);
      if (!partials.empty()) out[v.id] = partials[0].pixels;
    }
    return out;
  }

 private:
  TempFolder tmp_;
  kiln_session* session_ = nullptr;
};

float difference(const std::vector<kiln::PremultipliedRgba>& a, const std::vector<kiln::PremultipliedRgba>& b) {
  if (a.size() != b.size() || a.empty()) return INFINITY;
  float worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    worst = std::max({worst, std::abs(a[i].r - b[i].r), std::abs(a[i].g - b[i].g), std::abs(a[i].b - b[i].b),
                      std::abs(a[i].a - b[i].a)});
  return worst;
}

float maxAlpha(const std::vector<kiln::PremultipliedRgba>& a) {
  float m = 0;
  for (const auto& p : a) m = std::max(m, p.a);
  return m;
}

TEST(CApi, AnOlderStructSizeRendersWithTheDefaultsOfTheFieldsItLacks) {
  OneStep step;
  const std::vector<float> c = cells<float>(1);
  kiln_view full = baseView();
  const kiln_brick brick = baseBrick();
  // A caller built against API 2's kiln.h: its struct ends before API 3's fields.
  kiln_view old = full;
  old.id = 1;
  old.struct_size = offsetof(kiln_view, integration);
  old.integration = KILN_PRE_INTEGRATED;  // beyond its size: must be ignored
  old.max_error = 0.5;
  ASSERT_EQ(kiln_render_f32(step.session(), &full, &brick, c.data(), 0, 1, 3, kPoints), KILN_OK) << kiln_last_error();
  ASSERT_EQ(kiln_render_f32(step.session(), &old, &brick, c.data(), 0, 1, 3, kPoints), KILN_OK) << kiln_last_error();
  const auto pixels = step.finish();
  EXPECT_GT(maxAlpha(pixels.at(0)), 0.2f);
  EXPECT_EQ(difference(pixels.at(0), pixels.at(1)), 0.0f);
}

TEST(CApi, StructSizesOutsideWhatTheLibraryKnowsAreRefusedByName) {
  OneStep step;
  const std::vector<float> c = cells<float>(1);
  kiln_view v = baseView();
  kiln_brick b = baseBrick();
  v.struct_size = 0;  // never set by kiln_view_defaults
  EXPECT_EQ(kiln_render_f32(step.session(), &v, &b, c.data(), 0, 1, 3, kPoints), KILN_ERROR_INVALID_ARGUMENT);
  EXPECT_THAT(kiln_last_error(), HasSubstr("kiln_view struct_size is 0"));
  v = baseView();
  v.struct_size = sizeof(kiln_view) + 16;  // a newer kiln.h
  EXPECT_EQ(kiln_render_f32(step.session(), &v, &b, c.data(), 0, 1, 3, kPoints), KILN_ERROR_UNSUPPORTED);
  EXPECT_THAT(kiln_last_error(), HasSubstr("newer"));
  v = baseView();
  v.struct_size = offsetof(kiln_view, max_error);  // API 3's first kiln.h (integration, no budget yet)
  EXPECT_EQ(kiln_render_f32(step.session(), &v, &b, c.data(), 0, 1, 3, kPoints), KILN_OK) << kiln_last_error();
  v = baseView();
  v.struct_size = offsetof(kiln_view, integration) + 2;  // would copy half of `integration`
  EXPECT_EQ(kiln_render_f32(step.session(), &v, &b, c.data(), 0, 1, 3, kPoints), KILN_ERROR_INVALID_ARGUMENT);
  EXPECT_THAT(kiln_last_error(), HasSubstr("expected the size of a kiln.h's struct, " +
                                           std::to_string(offsetof(kiln_view, integration)) + " or " +
                                           std::to_string(offsetof(kiln_view, max_error)) + " or " +
                                           std::to_string(sizeof(kiln_view))));
  v = baseView();
  b.struct_size = 8;
  EXPECT_EQ(kiln_render_f32(step.session(), &v, &b, c.data(), 0, 1, 3, kPoints), KILN_ERROR_INVALID_ARGUMENT);
  EXPECT_THAT(kiln_last_error(), HasSubstr("kiln_brick struct_size is 8"));
  // The defaults functions fill only what the caller has.
  unsigned char small[offsetof(kiln_view, reconstruction) + 64];
  std::memset(small, 0xAB, sizeof small);
  kiln_view_defaults_sized(reinterpret_cast<kiln_view*>(small), offsetof(kiln_view, reconstruction));
  EXPECT_EQ(reinterpret_cast<kiln_view*>(small)->struct_size, offsetof(kiln_view, reconstruction));
  EXPECT_EQ(small[offsetof(kiln_view, reconstruction)], 0xAB);
  EXPECT_EQ(kiln_api_version(), KILN_API_VERSION);
}

TEST(CApi, DoubleCellsRenderAsTheirFloats) {
  OneStep step;
  const std::vector<float> f = cells<float>(1);
  std::vector<double> d = cells<double>(1);
  for (double& x : d) x = 1000 + 50 * x;  // a range far from [0, 1]
  kiln_view a = baseView(), b = baseView();
  b.id = 1;
  const kiln_brick brick = baseBrick();
  ASSERT_EQ(kiln_render_f32(step.session(), &a, &brick, f.data(), 0, 1, 3, kPoints), KILN_OK) << kiln_last_error();
  ASSERT_EQ(kiln_render_f64(step.session(), &b, &brick, d.data(), 1000, 1050, 3, kPoints), KILN_OK) << kiln_last_error();
  const auto pixels = step.finish();
  EXPECT_GT(maxAlpha(pixels.at(0)), 0.2f);
  EXPECT_LE(difference(pixels.at(0), pixels.at(1)), 1e-5f);
}

TEST(CApi, OwnedCellsWithGhostExchangeRenderAsABrickWithGhosts) {
  OneStep step;
  const std::vector<float> ghosted = cells<float>(1), owned = cells<float>(0);
  kiln_view a = baseView(), b = baseView();
  b.id = 1;
  const kiln_brick withGhosts = baseBrick();
  kiln_brick exchanged = baseBrick();
  exchanged.ghost_exchange = 1;
  ASSERT_EQ(kiln_render_f32(step.session(), &a, &withGhosts, ghosted.data(), 0, 1, 3, kPoints), KILN_OK);
  ASSERT_EQ(kiln_render_f32(step.session(), &b, &exchanged, owned.data(), 0, 1, 3, kPoints), KILN_OK)
      << kiln_last_error();
  const auto pixels = step.finish();
  EXPECT_GT(maxAlpha(pixels.at(0)), 0.2f);
  EXPECT_EQ(difference(pixels.at(0), pixels.at(1)), 0.0f);
}

// A brick whose cells start below 0 in a grid of unknown size (cell
// origins are the solver's own) renders with ghosts from the exchange; the
// exchange leaves the domain unknown rather than claim it starts at 0.
TEST(CApi, GhostExchangeOfABrickBelowTheOriginOfAnUnknownDomain) {
  OneStep step;
  const std::vector<float> owned = cells<float>(0);
  kiln_view v = baseView();
  kiln_brick b = baseBrick();
  b.ghost_exchange = 1;
  b.cell_origin[0] = -kCells / 2;  // cells -4..3: the agreed box does not start at 0
  b.grid_origin[0] = 0.5;          // the brick stays where the view looks
  EXPECT_EQ(kiln_render_f32(step.session(), &v, &b, owned.data(), 0, 1, 3, kPoints), KILN_OK) << kiln_last_error();
  // The same brick handed over with its ghosts (a lone brick's repeat its edge).
  const std::vector<float> ghosted = cells<float>(1);
  kiln_view w = baseView();
  w.id = 1;
  kiln_brick g = b;
  g.ghost_exchange = 0;
  EXPECT_EQ(kiln_render_f32(step.session(), &w, &g, ghosted.data(), 0, 1, 3, kPoints), KILN_OK) << kiln_last_error();
  const auto pixels = step.finish();
  EXPECT_GT(maxAlpha(pixels.at(0)), 0.2f);
  EXPECT_EQ(difference(pixels.at(0), pixels.at(1)), 0.0f);
}

TEST(CApi, GhostExchangeAmongSeveralFileWritersNeedsATeam) {
  TempFolder tmp;
  kiln_session* s = nullptr;
  ASSERT_EQ(kiln_open(&s, tmp.path().c_str(), 0, 2, 1), KILN_OK);
  ASSERT_EQ(kiln_begin_dump(s, 1), KILN_OK);
  const std::vector<float> owned = cells<float>(0);
  kiln_view v = baseView();
  kiln_brick b = baseBrick();
  b.ghost_exchange = 1;
  EXPECT_EQ(kiln_render_f32(s, &v, &b, owned.data(), 0, 1, 3, kPoints), KILN_ERROR_INVALID_ARGUMENT);
  EXPECT_THAT(kiln_last_error(), HasSubstr("kiln_open_team"));
  kiln_close(s);
}

TEST(CApi, ASolverChoosesTheDumpCompressionFromTheEnvironment) {
  // zstd where asked (the partial says so in its file), LZ4 by default, and
  // a wrong name is an error status naming the variable, not an exception.
  for (const char* choice : {"zstd:3", ""}) {
    ::setenv("KILN_DUMP_COMPRESSION", choice, 1);
    TempFolder tmp;
    kiln_session* s = nullptr;
    ASSERT_EQ(kiln_open(&s, tmp.path().c_str(), 0, 1, 1), KILN_OK) << kiln_last_error();
    ASSERT_EQ(kiln_begin_dump(s, 1), KILN_OK);
    const std::vector<float> c = cells<float>(1);
    kiln_view v = baseView();
    kiln_brick b = baseBrick();
    ASSERT_EQ(kiln_render_f32(s, &v, &b, c.data(), 0, 1, 3, kPoints), KILN_OK) << kiln_last_error();
    ASSERT_EQ(kiln_end_dump(s), KILN_OK);
    ASSERT_EQ(kiln_close(s), KILN_OK);
    const kiln::formats::DumpReader reader(tmp.path() / "dump.000001" / "rank.000000.kiln");
    EXPECT_EQ(reader.storageOf(reader.index().back()).compression,
              *choice ? kiln::formats::PixelCompression::Zstd : kiln::formats::PixelCompression::Lz4) << choice;
  }
  ::setenv("KILN_DUMP_COMPRESSION", "gzip", 1);
  TempFolder tmp;
  kiln_session* s = nullptr;
  EXPECT_EQ(kiln_open(&s, tmp.path().c_str(), 0, 1, 1), KILN_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(s, nullptr);
  EXPECT_THAT(kiln_last_error(), HasSubstr("KILN_DUMP_COMPRESSION: dump compression 'gzip'"));
  ::unsetenv("KILN_DUMP_COMPRESSION");
}

TEST(CApi, NodeCentredAndStretchedBricksAreDescribedInTheStruct) {
  // The same samples as nodes at i/(n-1) and as a stretched axis listing
  // those node positions: one image.
  OneStep step;
  const std::vector<float> c = cells<float>(1);
  kiln_view a = baseView(), b = baseView();
  b.id = 1;
  kiln_brick nodes = baseBrick();
  nodes.centering = KILN_NODE_CENTRED;
  for (int i = 0; i < 3; ++i) nodes.domain_size[i] = kCells, nodes.cell_size[i] = 1.0 / (kCells - 1);
  kiln_brick listed = nodes;
  std::vector<double> z;
  for (int i = -1; i <= kCells; ++i) z.push_back(static_cast<double>(i) / (kCells - 1));
  listed.coordinates[2] = z.data();
  ASSERT_EQ(kiln_render_f32(step.session(), &a, &nodes, c.data(), 0, 1, 3, kPoints), KILN_OK) << kiln_last_error();
  ASSERT_EQ(kiln_render_f32(step.session(), &b, &listed, c.data(), 0, 1, 3, kPoints), KILN_OK) << kiln_last_error();
  const auto pixels = step.finish();
  EXPECT_GT(maxAlpha(pixels.at(0)), 0.2f);
  EXPECT_LE(difference(pixels.at(0), pixels.at(1)), 2e-3f);
}

TEST(CApi, EveryEffectReachesTheRenderer) {
  OneStep step;
  const std::vector<float> c = cells<float>(1);
  const kiln_brick brick = baseBrick();
  kiln_view plain = baseView();
  std::vector<kiln_view> variants;
  const auto variant = [&](auto&& change) {
    kiln_view v = plain;
    v.id = static_cast<std::uint32_t>(variants.size() + 1);
    change(v);
    variants.push_back(v);
  };
  variant([](kiln_view& v) { v.shading = 1; });
  variant([](kiln_view& v) { v.maximum_intensity = 1; });
  variant([](kiln_view& v) { v.depth_cue = 0.8f, v.cue_near = 1, v.cue_far = 3; });
  variant([](kiln_view& v) { v.reconstruction = KILN_NEAREST; });
  variant([](kiln_view& v) { v.opacity_correction = 0; });
  variant([](kiln_view& v) { v.integration = KILN_PRE_INTEGRATED, v.step *= 8; });
  variant([](kiln_view& v) {
    v.half_space_count = 1;
    v.half_space_normal[0][0] = 1, v.half_space_point[0][0] = 0.5;
    v.highlight_width = 0.05;
  });
  ASSERT_EQ(kiln_render_f32(step.session(), &plain, &brick, c.data(), 0, 1, 3, kPoints), KILN_OK);
  for (const kiln_view& v : variants)
    ASSERT_EQ(kiln_render_f32(step.session(), &v, &brick, c.data(), 0, 1, 3, kPoints), KILN_OK) << kiln_last_error();
  const auto pixels = step.finish();
  for (const kiln_view& v : variants) EXPECT_GT(difference(pixels.at(0), pixels.at(v.id)), 0.01f) << "view " << v.id;
}

TEST(CApi, ViewsComeFromAViewsFileWithEveryField) {
  TempFolder tmp;
  const std::string file = (tmp.path() / "views.toml").string();
  {
    std::ofstream out(file);
    out << "[[view]]\nname = \"side\"\nwidth = 320\nheight = 200\nreconstruction = \"cubic-bspline\"\n"
           "effects = {shading = true}\n[[view]]\nname = \"top\"\nprojection = \"orthographic\"\n"
           "integration = \"pre-integrated\"\n[[view]]\nname = \"budget\"\nerror = 0.002\n";
  }
  const double lo[3] = {0, 0, 0}, hi[3] = {2, 1, 1};
  kiln_view views[4];
  std::int32_t count = 0;
  ASSERT_EQ(kiln_views_from_file(file.c_str(), lo, hi, 0.01, views, 4, &count), KILN_OK) << kiln_last_error();
  ASSERT_EQ(count, 3);
  EXPECT_STREQ(views[0].name, "side");
  EXPECT_EQ(views[0].integration, KILN_POINT_SAMPLED);
  EXPECT_EQ(views[1].integration, KILN_PRE_INTEGRATED);
  EXPECT_EQ(views[0].max_error, 0.0);
  EXPECT_EQ(views[2].max_error, 0.002);
  EXPECT_EQ(views[0].width, 320);
  EXPECT_EQ(views[0].reconstruction, KILN_CUBIC_BSPLINE);
  EXPECT_EQ(views[0].shading, 1);
  EXPECT_EQ(views[0].struct_size, sizeof(kiln_view));
  EXPECT_EQ(views[1].projection, KILN_ORTHOGRAPHIC);
  EXPECT_EQ(views[1].id, 1u);
  EXPECT_EQ(kiln_views_from_file(file.c_str(), lo, hi, 0.01, views, 1, &count), KILN_ERROR_INVALID_ARGUMENT);
  EXPECT_THAT(kiln_last_error(), HasSubstr("3 views; the array holds 1"));
  {
    std::ofstream out(file);
    out << "[[view]]\nname = \"x\"\nprojection = \"fisheye\"\n";
  }
  EXPECT_EQ(kiln_views_from_file(file.c_str(), lo, hi, 0.01, views, 4, &count), KILN_ERROR_INVALID_ARGUMENT);
  EXPECT_THAT(kiln_last_error(), HasSubstr("views.toml"));
  EXPECT_THAT(kiln_last_error(), HasSubstr("fisheye"));
}



// Every refusal of a render call's own arguments (NULL arrays, a bad
// transfer function, a bad ghost width) is the view's loss in the dump, with
// the reason, as the session's own refusals are: a finish names it instead of
// finishing an image without the brick. (They were refused before the session
// saw them: the file said nothing, and a ghost exchange waited for them.)
TEST(CApi, ARefusedRenderCallIsRecordedAsTheViewsLoss) {
  const std::vector<float> owned = cells<float>(1);
  const float badPoints[10] = {0.5f, 0, 0, 0, 0.1f, 0.2f, 0, 0, 0, 0.1f};  // f not ascending
  struct Case {
    const char* what;
    std::function<kiln_status(kiln_session*, kiln_view&, kiln_brick&)> call;
    const char* reason;
  };
  const std::vector<Case> cases = {
      {"NULL cells", [&](kiln_session* s, kiln_view& v, kiln_brick& b) { return kiln_render_f32(s, &v, &b, nullptr, 0, 1, 3, kPoints); },
       "cells is NULL"},
      {"NULL points", [&](kiln_session* s, kiln_view& v, kiln_brick& b) { return kiln_render_f32(s, &v, &b, owned.data(), 0, 1, 3, nullptr); },
       "points is NULL"},
      {"points out of order", [&](kiln_session* s, kiln_view& v, kiln_brick& b) { return kiln_render_f32(s, &v, &b, owned.data(), 0, 1, 2, badPoints); },
       "transfer function"},
      {"NULL colour table", [&](kiln_session* s, kiln_view& v, kiln_brick& b) {
         const std::vector<std::uint8_t> bytes(owned.size());
         return kiln_render_u8(s, &v, &b, bytes.data(), nullptr);
       }, "color_table is NULL"},
      {"negative exchange width", [&](kiln_session* s, kiln_view& v, kiln_brick& b) {
         b.ghost_exchange = 1, b.ghost_width = -1;
         return kiln_render_f32(s, &v, &b, cells<float>(0).data(), 0, 1, 3, kPoints);
       }, "ghost_exchange with ghost_width -1; expected 1..16"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    OneStep step;
    kiln_view v = baseView();
    v.id = 3;
    kiln_brick b = baseBrick();
    EXPECT_EQ(c.call(step.session(), v, b), KILN_ERROR_INVALID_ARGUMENT);
    EXPECT_THAT(kiln_last_error(), HasSubstr(c.reason));
    const kiln::formats::DumpReader reader(step.end());
    ASSERT_TRUE(reader.team().has_value());
    ASSERT_EQ(reader.team()->missing.size(), 1u);
    EXPECT_EQ(reader.team()->missing[0].view, std::optional<std::uint32_t>(3));
    EXPECT_THAT(reader.team()->missing[0].reason, HasSubstr(c.reason));
  }
}

// Values no solver means are refused by name before they size an
// allocation, overflow an index or start a march of hours.
TEST(CApi, BricksAndViewsBeyondAnyMachineAreRefusedByName) {
  const std::vector<float> ghosted = cells<float>(1);
  struct Case {
    const char* what;
    std::function<void(kiln_view&, kiln_brick&)> change;
    const char* expected;
  };
  const std::vector<Case> cases = {
      {"ghost width 1000 to exchange", [](kiln_view&, kiln_brick& b) { b.ghost_exchange = 1, b.ghost_width = 1000; },
       "ghost_width 1000; expected 1..16"},
      {"ghost width 1000 in the array", [](kiln_view&, kiln_brick& b) { b.ghost_width = 1000; }, "ghost width 1000; expected 0..16"},
      {"cells outside the domain", [](kiln_view&, kiln_brick& b) {
         for (int a = 0; a < 3; ++a) b.domain_size[a] = 16;
         b.cell_origin[0] = 12;
       }, "cells 12..19 along axis 0 lie outside the domain's 0..15"},
      {"a NaN clip bound", [](kiln_view& v, kiln_brick&) { v.clip_lo[0] = NAN; }, "clip box along axis 0"},
      {"an inverted clip box", [](kiln_view& v, kiln_brick&) { v.clip_lo[1] = 1, v.clip_hi[1] = 0; }, "clip box along axis 1 is [1, 0)"},
      {"infinite shininess", [](kiln_view& v, kiln_brick&) { v.shininess = INFINITY; }, "shininess inf"},
      {"a NaN shell radius", [](kiln_view& v, kiln_brick&) {
         v.shell_count = 2, v.shell_radii[0] = 0.1, v.shell_radii[1] = NAN;
       }, "shell radius 1 is nan"},
      {"a step of 1e-12", [](kiln_view& v, kiln_brick&) { v.step = 1e-12; }, "expected at least 1/1048576 of it"},
      {"a 65536 x 65536 image", [](kiln_view& v, kiln_brick&) { v.width = v.height = 65536; }, "is 4294967296 pixels"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    OneStep step;
    kiln_view v = baseView();
    kiln_brick b = baseBrick();
    c.change(v, b);
    EXPECT_EQ(kiln_render_f32(step.session(), &v, &b, ghosted.data(), 0, 1, 3, kPoints), KILN_ERROR_INVALID_ARGUMENT);
    EXPECT_THAT(kiln_last_error(), HasSubstr(c.expected));
  }
}

// The largest dump numbers (20 digits) are listed like any other.
TEST(CApi, TheLargestDumpNumbersAreListed) {
  TempFolder tmp;
  kiln_session* s = nullptr;
  ASSERT_EQ(kiln_open(&s, tmp.path().c_str(), 0, 1, 1), KILN_OK);
  const std::uint64_t last = std::numeric_limits<std::uint64_t>::max();
  ASSERT_EQ(kiln_begin_dump(s, last), KILN_OK);
  EXPECT_EQ(kiln_end_dump(s), KILN_OK) << kiln_last_error();
  EXPECT_EQ(kiln_close(s), KILN_OK);
  std::filesystem::create_directory(tmp.path() / "dump.99999999999999999999");  // past 2^64: not a dump number
  EXPECT_EQ(kiln::formats::listDumpSteps(tmp.path()), std::vector<std::uint64_t>{last});
}

}  // namespace
