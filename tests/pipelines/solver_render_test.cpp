// SPDX-License-Identifier: Apache-2.0
// `kiln render` of solver output: a single bright cell at a known place in
// small netCDF (WRF and CM1 layouts) and HDF5 files must appear at the right
// pixel of a top-down view; fill values are transparent; bad input gets
// errors that name the file and what is wrong.
#include "kiln_test.h"
#include "solver_files.h"

#include <fstream>

#include <fmt/format.h>

#include "kiln/core/error.h"
#include "kiln/formats/dump.h"
#include "kiln/formats/image_io.h"
#include "kiln/formats/solver_file.h"
#include "kiln/pipelines/solver_render.h"

namespace kiln::pipelines {
namespace {

using kiln::testing::TempFolder;
using namespace kiln::testing;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

// A top-down orthographic view that covers the domain exactly, 4 pixels per cell.
fs::path topDownViews(const fs::path& dir) {
  const fs::path path = dir / "views.toml";
  std::ofstream(path) << "[[view]]\nname = \"top\"\nprojection = \"orthographic\"\n"
                         "eye = [0.5, 0.5, 3.0]\nlook_at = [0.5, 0.5, 0.0]\nup = [0, 1, 0]\n"
                         "height_fraction = " << static_cast<double>(NY) / NX << "\nwidth = " << 4 * NX
                      << "\nheight = " << 4 * NY << "\nstep = 0.25\nprecision = \"f32\"\n";
  return path;
}

// Where the brightest pixel of an image is.
std::pair<int, int> brightest(const RgbaImage& img) {
  std::pair<int, int> at{-1, -1};
  float best = -1;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      if (img.at(x, y).r > best) best = img.at(x, y).r, at = {x, y};
  return at;
}

void expectBrightCellAtItsPixel(const std::string& input, const std::string& var, const TempFolder& tmp,
                                formats::ArrayOrder order = formats::ArrayOrder::C) {
  SolverRenderOptions o;
  o.input = input;
  o.variable = var;
  o.order = order;
  o.times = "1";
  o.viewsFile = topDownViews(tmp.path());
  o.image = tmp.path() / "top.png";
  o.scaling.mode = Scaling::Mode::Range;
  o.scaling.low = 0.0, o.scaling.high = 1.0;
  o.colormap = "grey";
  o.opacity = 1.0;
  o.spacing = std::array<double, 3>{1, 1, 1};
  o.bricks = {3, 2, 2};  // a brick boundary runs next to the cell
  const SolverRenderSummary s = renderSolverOutput(o);
  ASSERT_EQ(s.images.size(), 1u);
  const auto [x, y] = brightest(formats::readImage(s.images[0]));
  // Cell (BI, BJ) covers pixels [4 BI, 4 BI + 4) across and, counted from the top, [4 (NY - 1 - BJ), +4).
  EXPECT_NEAR(x, 4 * BI + 1.5, 2.0) << input;
  EXPECT_NEAR(y, 4 * (NY - 1 - BJ) + 1.5, 2.0) << input;
}

TEST(SolverRender, WrfBrightCellLandsOnItsPixel) {
  TempFolder tmp;
  expectBrightCellAtItsPixel(writeWrf(tmp.path()).string(), "QCLOUD", tmp);
}

TEST(SolverRender, Cm1BrightCellLandsOnItsPixel) {
  TempFolder tmp;
  expectBrightCellAtItsPixel(writeWrf(tmp.path(), true).string(), "qc", tmp);
}

// An orthographic view from -y covering the domain's x-z face.
fs::path sideViews(const fs::path& dir, double heightFraction, int width, int height) {
  const fs::path path = dir / "side.toml";
  std::ofstream(path) << "[[view]]\nname = \"side\"\nprojection = \"orthographic\"\n"
                         "eye = [0.5, -3.0, 0.5]\nlook_at = [0.5, 0.5, 0.5]\nup = [0, 0, 1]\n"
                         "height_fraction = " << heightFraction << "\nwidth = " << width << "\nheight = " << height
                      << "\nstep = 0.25\nprecision = \"f32\"\n";
  return path;
}

TEST(SolverRender, Cm1StretchedLevelsPutTheCellAtItsHeight) {
  // zh grows 10% per level: the bright cell (level BK) sits at zh[BK] above
  // the lowest face, not at (BK + 1/2) / NZ of the height as uniform cells put it.
  TempFolder tmp;
  SolverRenderOptions o;
  o.input = writeWrf(tmp.path(), true).string();
  o.variable = "qc";
  o.times = "1";
  const formats::GridDescription g = formats::SolverFile::open(o.input)->describe("qc");
  const double bottom = g.faces[2].front(), top = g.faces[2].back();
  const double width = 500.0 * NX, depth = top - bottom;
  const int pxWidth = 12 * NX, pxHeight = static_cast<int>(std::lround(pxWidth * depth / width));
  o.viewsFile = sideViews(tmp.path(), depth / width, pxWidth, pxHeight);
  o.scaling.mode = Scaling::Mode::Range;
  o.scaling.low = 0.0, o.scaling.high = 1.0;
  o.colormap = "grey";
  o.opacity = 1.0;
  RgbaImage images[2];
  for (int split = 0; split < 2; ++split) {
    o.bricks = split ? std::array<int, 3>{3, 2, 3} : std::array<int, 3>{1, 1, 1};
    o.image = tmp.path() / fmt::format("side{}.png", split);
    const SolverRenderSummary s = renderSolverOutput(o);
    ASSERT_EQ(s.images.size(), 1u);
    images[split] = formats::readImage(s.images[0]);
  }
  const auto [x, y] = brightest(images[0]);
  const double expectedRow = (1 - (cm1CentreHeight(BK) - bottom) / depth) * pxHeight;
  const double uniformRow = (1 - (BK + 0.5) / NZ) * pxHeight;
  EXPECT_NEAR(x, 12 * BI + 5.5, 3.0);
  EXPECT_NEAR(y, expectedRow, 3.0);
  EXPECT_GT(std::abs(expectedRow - uniformRow), 8.0) << "the test must tell stretched from uniform";
  EXPECT_LE(maxDifference(images[0], images[1]), 1.0f / 255) << "a split of a stretched grid shows";
}

TEST(SolverRender, Hdf5InCAndFortranOrder) {
  TempFolder tmp;
  expectBrightCellAtItsPixel(writeHdf5(tmp.path(), false).string() + ":/fields/density", "density", tmp);
  expectBrightCellAtItsPixel(writeHdf5(tmp.path(), true).string() + ":/fields/density", "density", tmp,
                             formats::ArrayOrder::Fortran);
}

TEST(SolverRender, BadInputIsNamed) {
  TempFolder tmp;
  const std::string wrf = writeWrf(tmp.path()).string();
  SolverRenderOptions o;
  o.input = wrf;
  o.image = tmp.path() / "x.png";
  o.variable = "QSNOW";
  KILN_EXPECT_THROW_WITH(renderSolverOutput(o), InvalidArgument, HasSubstr("no variable 'QSNOW'"),
                         HasSubstr("QCLOUD, U, QRAIN"));
  o.variable = "HGT";
  KILN_EXPECT_THROW_WITH(renderSolverOutput(o), InvalidArgument, HasSubstr("'HGT' has 2 spatial dimensions (Time, south_north, west_east)"));
  o.variable = "QCLOUD";
  o.times = "5";
  KILN_EXPECT_THROW_WITH(renderSolverOutput(o), InvalidArgument, HasSubstr("--time 5 is out of range"),
                         HasSubstr("2 times"));
  // std::stol stopped at the 'x' (time 1); the whole text is the time.
  for (const char* bad : {"1x", "0:1junk", "0:1:1", "99999999999999999999"}) {
    o.times = bad;
    KILN_EXPECT_THROW_WITH(renderSolverOutput(o), InvalidArgument,
                           HasSubstr(fmt::format("--time '{}': expected T, A:B or all", bad)));
  }
  o.times = "0";
  o.variable = "QRAIN";  // every value is the fill value
  KILN_EXPECT_THROW_WITH(renderSolverOutput(o), InvalidArgument, HasSubstr("no valid value"));
  o.input = (tmp.path() / "nope.nc").string();
  KILN_EXPECT_THROW_WITH(renderSolverOutput(o), IoError, HasSubstr("nope.nc: no such file"));
  { std::ofstream(tmp.path() / "text.nc") << "not netcdf"; }
  o.input = (tmp.path() / "text.nc").string();
  KILN_EXPECT_THROW_WITH(renderSolverOutput(o), FormatError, HasSubstr("not a netCDF file"));
  o.input = writeHdf5(tmp.path(), false).string() + ":/fields/nothing";
  KILN_EXPECT_THROW_WITH(renderSolverOutput(o), InvalidArgument, HasSubstr("no dataset '/fields/nothing'"));
  // A mapping from values to colours that cannot be the one asked for is
  // refused, not clamped or nudged (an inverted range used to become a
  // range a millionth wide; an opacity of 2, 1).
  o.input = wrf;
  o.variable = "QCLOUD";
  const auto refused = [&](auto change, const char* message) {
    SolverRenderOptions bad = o;
    change(bad);
    KILN_EXPECT_THROW_WITH(renderSolverOutput(bad), InvalidArgument, HasSubstr(message));
  };
  refused([](SolverRenderOptions& b) { b.scaling.mode = Scaling::Mode::Range, b.scaling.low = 1, b.scaling.high = 0; },
          "--range 1:0: expected LOW < HIGH");
  refused([](SolverRenderOptions& b) { b.scaling.mode = Scaling::Mode::Log, b.scaling.low = 2, b.scaling.high = 2; },
          "--log 2:2: expected LOW < HIGH");
  refused([](SolverRenderOptions& b) { b.scaling.lowPercentile = 99, b.scaling.highPercentile = 1; },
          "--percentiles 99:1: expected 0 <= LOW < HIGH <= 100");
  refused([](SolverRenderOptions& b) { b.opacity = 2; }, "--opacity 2: expected an opacity per cell in [0, 1]");
  refused([](SolverRenderOptions& b) { b.verticalScale = 0; }, "--vertical-scale 0: expected a finite factor > 0");
  EXPECT_FALSE(fs::exists(tmp.path() / "x.png"));
  // Each brick has its own writer thread: thousands in one process are refused before any is made.
  o.input = (tmp.path() / "storm.nc").string();
  formats::writeWrfExample(o.input, formats::SyntheticStorm{});  // 40 x 32 x 16 cells
  o.bricks = {40, 32, 4};
  KILN_EXPECT_THROW_WITH(renderSolverOutput(o), InvalidArgument,
                         HasSubstr("--bricks 40x32x4 makes 5120 bricks in one process; expected at most 4096"));
}

// A grid split without --bricks gets bricks of about 96 cells, larger when
// that would make more than one process can write; a given split is kept.
TEST(SolverRender, TheDefaultSplitFitsOneProcess) {
  EXPECT_EQ(bricksForOneProcess({40, 32, 16}, {0, 0, 0}, 4096), (std::array<int, 3>{1, 1, 1}));
  EXPECT_EQ(bricksForOneProcess({400, 200, 100}, {0, 0, 0}, 4096), (std::array<int, 3>{5, 3, 2}));
  // 10^12 cells: 105^3 bricks of 96, 14^3 = 2744 of 768.
  EXPECT_EQ(bricksForOneProcess({10000, 10000, 10000}, {0, 0, 0}, 4096), (std::array<int, 3>{14, 14, 14}));
  EXPECT_EQ(bricksForOneProcess({10000, 10000, 10000}, {2, 0, 0}, 4096), (std::array<int, 3>{2, 27, 27}));
  EXPECT_EQ(bricksForOneProcess({40, 32, 16}, {40, 32, 4}, 4096), (std::array<int, 3>{40, 32, 4}));  // refused later
}

TEST(SolverRender, ColormapFileAndLogScaling) {
  TempFolder tmp;
  const fs::path table = tmp.path() / "red.txt";
  std::ofstream(table) << "# f r g b a\n0 1 0 0 0\n1 1 0 0 1\n";
  SolverRenderOptions o;
  o.input = writeWrf(tmp.path()).string();
  o.variable = "QCLOUD";
  o.times = "1";
  o.viewsFile = topDownViews(tmp.path());
  o.image = tmp.path() / "red.png";
  o.colormapFile = table;
  o.scaling.mode = Scaling::Mode::Log;  // zeros are not positive: transparent
  o.scaling.low = 0.01, o.scaling.high = 1.0;
  o.spacing = std::array<double, 3>{1, 1, 1};
  const SolverRenderSummary s = renderSolverOutput(o);
  EXPECT_DOUBLE_EQ(s.valueLow, -2.0);
  EXPECT_DOUBLE_EQ(s.valueHigh, 0.0);
  const RgbaImage img = formats::readImage(s.images[0]);
  const auto [x, y] = brightest(img);
  EXPECT_GT(img.at(x, y).r, 0.5f);
  EXPECT_EQ(img.at(x, y).g, 0.0f);
  EXPECT_EQ(img.at(0, 0).r, 0.0f);  // log of 0: transparent, black background
}

TEST(SolverRender, DefaultViewAndDumpsPerTime) {
  TempFolder tmp;
  SolverRenderOptions o;
  o.input = writeWrf(tmp.path()).string();
  o.variable = "U";
  o.times = "all";
  o.dumpRoot = tmp.path() / "dumps";
  o.width = 64, o.height = 48;
  const SolverRenderSummary s = renderSolverOutput(o);
  EXPECT_EQ(s.views.size(), 1u);
  EXPECT_EQ(s.views[0].name, "oblique");
  EXPECT_EQ(formats::listDumpSteps(o.dumpRoot), (std::vector<std::uint64_t>{0, 1}));
  EXPECT_GT(s.valueHigh, s.valueLow);
}

}  // namespace
}  // namespace kiln::pipelines
