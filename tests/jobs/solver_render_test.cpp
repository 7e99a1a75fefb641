// SPDX-License-Identifier: Apache-2.0
// Solver output in: small netCDF (WRF and CM1 layouts, staggered variables)
// and HDF5 files written here with the real libraries. A single bright cell
// at a known place must appear at the right pixel of a top-down view;
// staggered variables average to cell centres; fill values are transparent;
// bad input gets errors that name the file and what is wrong.
#include "test_util.h"

#include <hdf5.h>
#include <netcdf.h>

#include <fstream>

#include <fmt/format.h>

#include "kiln/core/error.h"
#include "kiln/formats/dump.h"
#include "kiln/formats/image_io.h"
#include "kiln/formats/solver_file.h"
#include "kiln/jobs/solver_render.h"

namespace kiln::jobs {
namespace {

using kiln::testing::TempFolder;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

constexpr int NX = 12, NY = 8, NZ = 6, NT = 2;
constexpr int BI = 7, BJ = 2, BK = 3;  // the bright cell

void ok(int rc) { ASSERT_EQ(rc, NC_NOERR) << nc_strerror(rc); }

// A WRF-layout file: QCLOUD is 1 at (BI, BJ, BK) at time 1 and 0 elsewhere;
// U (west_east_stag) is i at face i; a 2-D variable; a _FillValue'd QRAIN.
fs::path writeWrf(const fs::path& dir, bool cm1 = false) {
  const fs::path path = dir / (cm1 ? "cm1out.nc" : "wrfout.nc");
  int id, t, z, y, x, xs, qc, u, hgt, qr, xh, yh, zh;
  ok(nc_create(path.c_str(), NC_CLOBBER | NC_NETCDF4, &id));
  ok(nc_def_dim(id, cm1 ? "time" : "Time", NC_UNLIMITED, &t));
  ok(nc_def_dim(id, cm1 ? "nk" : "bottom_top", NZ, &z));
  ok(nc_def_dim(id, cm1 ? "nj" : "south_north", NY, &y));
  ok(nc_def_dim(id, cm1 ? "ni" : "west_east", NX, &x));
  ok(nc_def_dim(id, cm1 ? "nip1" : "west_east_stag", NX + 1, &xs));
  const int d4[4] = {t, z, y, x}, d4s[4] = {t, z, y, xs}, d3[3] = {t, y, x};
  ok(nc_def_var(id, cm1 ? "qc" : "QCLOUD", NC_FLOAT, 4, d4, &qc));
  ok(nc_def_var(id, cm1 ? "u" : "U", NC_FLOAT, 4, d4s, &u));
  ok(nc_def_var(id, cm1 ? "qr" : "QRAIN", NC_FLOAT, 4, d4, &qr));
  ok(nc_def_var(id, "HGT", NC_FLOAT, 3, d3, &hgt));
  const float fill = -999.0f, dx = 500.0f;
  ok(nc_put_att_float(id, qr, "_FillValue", NC_FLOAT, 1, &fill));
  if (cm1) {
    ok(nc_def_var(id, "xh", NC_FLOAT, 1, &x, &xh));
    ok(nc_def_var(id, "yh", NC_FLOAT, 1, &y, &yh));
    ok(nc_def_var(id, "zh", NC_FLOAT, 1, &z, &zh));
    for (int v : {xh, yh, zh}) ok(nc_put_att_text(id, v, "units", 2, "km"));
  } else {
    ok(nc_put_att_float(id, NC_GLOBAL, "DX", NC_FLOAT, 1, &dx));
    ok(nc_put_att_float(id, NC_GLOBAL, "DY", NC_FLOAT, 1, &dx));
  }
  ok(nc_enddef(id));
  for (int time = 0; time < NT; ++time) {
    std::vector<float> q(NX * NY * NZ, 0.0f), uu((NX + 1) * NY * NZ), r(NX * NY * NZ, fill);
    if (time == 1) q[static_cast<std::size_t>(BI + NX * (BJ + NY * BK))] = 1.0f;
    for (int k = 0; k < NZ; ++k)
      for (int j = 0; j < NY; ++j)
        for (int i = 0; i <= NX; ++i) uu[static_cast<std::size_t>(i + (NX + 1) * (j + NY * k))] = static_cast<float>(i);
    const size_t start[4] = {static_cast<size_t>(time), 0, 0, 0};
    const size_t count[4] = {1, NZ, NY, NX}, countS[4] = {1, NZ, NY, NX + 1};
    ok(nc_put_vara_float(id, qc, start, count, q.data()));
    ok(nc_put_vara_float(id, u, start, countS, uu.data()));
    ok(nc_put_vara_float(id, qr, start, count, r.data()));
  }
  if (cm1) {
    std::vector<float> cx(NX), cy(NY), cz(NZ);
    for (int i = 0; i < NX; ++i) cx[static_cast<std::size_t>(i)] = 0.5f * (static_cast<float>(i) + 0.5f);
    for (int j = 0; j < NY; ++j) cy[static_cast<std::size_t>(j)] = 0.5f * (static_cast<float>(j) + 0.5f);
    for (int k = 0; k < NZ; ++k) cz[static_cast<std::size_t>(k)] = 0.5f * (static_cast<float>(k) + 0.5f) * (1 + 0.1f * static_cast<float>(k));
    ok(nc_put_var_float(id, xh, cx.data()));
    ok(nc_put_var_float(id, yh, cy.data()));
    ok(nc_put_var_float(id, zh, cz.data()));
  }
  ok(nc_close(id));
  return path;
}

// The same bright cell in an HDF5 dataset, rank 4, in C or Fortran dimension order.
fs::path writeHdf5(const fs::path& dir, bool fortran) {
  const fs::path path = dir / (fortran ? "f.h5" : "c.h5");
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  const hid_t group = H5Gcreate2(file, "/fields", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const hsize_t cdims[4] = {NT, NZ, NY, NX}, fdims[4] = {NX, NY, NZ, NT};
  const hid_t space = H5Screate_simple(4, fortran ? fdims : cdims, nullptr);
  const hid_t data = H5Dcreate2(group, "density", H5T_NATIVE_FLOAT, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  std::vector<float> v(NT * NZ * NY * NX, 0.0f);
  if (fortran) v[static_cast<std::size_t>(((BI * NY + BJ) * NZ + BK) * NT + 1)] = 1.0f;  // [x][y][z][t], t fastest
  else v[static_cast<std::size_t>(((1 * NZ + BK) * NY + BJ) * NX + BI)] = 1.0f;           // [t][z][y][x]
  H5Dwrite(data, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Dclose(data);
  H5Sclose(space);
  H5Gclose(group);
  H5Fclose(file);
  return path;
}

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

TEST(SolverRender, Hdf5InCAndFortranOrder) {
  TempFolder tmp;
  expectBrightCellAtItsPixel(writeHdf5(tmp.path(), false).string() + ":/fields/density", "density", tmp);
  expectBrightCellAtItsPixel(writeHdf5(tmp.path(), true).string() + ":/fields/density", "density", tmp,
                             formats::ArrayOrder::Fortran);
}

TEST(SolverFile, StaggeredVariablesAverageToCellCentres) {
  TempFolder tmp;
  const auto file = formats::SolverFile::open(writeWrf(tmp.path()).string());
  const formats::GridDescription g = file->describe("U");
  EXPECT_EQ(g.conventions, "WRF");
  EXPECT_EQ(g.cells, (std::array<std::int64_t, 3>{NX, NY, NZ}));
  EXPECT_EQ(g.spacing, (std::array<double, 3>{500, 500, 500}));
  std::vector<float> cells;
  file->read("U", 0, {4, 0, 0}, {3, 2, 2}, 1, cells);  // cells 3..7 with ghosts
  ASSERT_EQ(cells.size(), 5u * 4u * 4u);
  for (int i = 0; i < 5; ++i) EXPECT_FLOAT_EQ(cells[static_cast<std::size_t>(i + 5 * 5)], 3.5f + static_cast<float>(i));
  file->read("U", 0, {0, 0, 0}, {2, 2, 2}, 1, cells);  // ghosts beyond x = 0 repeat cell 0
  EXPECT_FLOAT_EQ(cells[4 * 4 + 0 + 4], cells[4 * 4 + 1 + 4]);
  EXPECT_FLOAT_EQ(cells[4 * 4 + 1 + 4], 0.5f);
  // speed(U, U) = sqrt(2) U; QCLOUD + U sums; QRAIN's fill is NaN.
  file->read("speed(U,U)", 0, {4, 0, 0}, {1, 1, 1}, 0, cells);
  EXPECT_FLOAT_EQ(cells[0], std::sqrt(2.0f) * 4.5f);
  file->read("QCLOUD+U", 1, {BI, BJ, BK}, {1, 1, 1}, 0, cells);
  EXPECT_FLOAT_EQ(cells[0], 1.0f + static_cast<float>(BI) + 0.5f);
  file->read("QRAIN", 0, {0, 0, 0}, {1, 1, 1}, 0, cells);
  EXPECT_TRUE(std::isnan(cells[0]));
}

TEST(SolverFile, Cm1SpacingComesFromTheCoordinatesAndStretchingIsNoted) {
  TempFolder tmp;
  const formats::GridDescription g = formats::SolverFile::open(writeWrf(tmp.path(), true).string())->describe("qc");
  EXPECT_EQ(g.conventions, "CM1");
  EXPECT_NEAR(g.spacing[0], 500.0, 1e-3);
  EXPECT_THAT(g.notes, ::testing::Contains(HasSubstr("zh is stretched")));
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
  EXPECT_FALSE(fs::exists(tmp.path() / "x.png"));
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

TEST(SolverRender, ViewsFileCarriesAccuracyEffectsAndOutputPatterns) {
  TempFolder tmp;
  const std::filesystem::path file = tmp.path() / "views.toml";
  {
    std::ofstream out(file);
    out << "[[view]]\nname = \"shaded\"\nreconstruction = \"cubic-bspline\"\nopacity_correction = false\n"
           "output = \"frames/{view}.{dump}\"\n"
           "effects = {shading = true, light = [1, 0, 1], depth_cue = 0.5, mip = false, highlight = 0.01}\n"
           "[[view]]\nname = \"mip\"\neffects = {mip = true, sparkle = 1}\n";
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
}  // namespace kiln::jobs
