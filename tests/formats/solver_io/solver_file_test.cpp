// SPDX-License-Identifier: Apache-2.0
// Solver files read a brick at a time: staggered variables average to cell
// centres, ghosts repeat the edge, sums and speeds, fill values are NaN;
// CM1 spacing comes from its coordinates.
#include "kiln_test.h"
#include "solver_files.h"

#include <hdf5.h>
#include <netcdf.h>

#include <cmath>
#include <functional>
#include <limits>

#include "kiln/core/error.h"
#include "kiln/formats/solver_file.h"

namespace kiln::formats {
namespace {

using kiln::testing::TempFolder;
using namespace kiln::testing;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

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
  // No zf in the file: faces midway between the centres, the ends extrapolated.
  ASSERT_EQ(g.faces[2].size(), static_cast<std::size_t>(NZ + 1));
  EXPECT_TRUE(g.faces[0].empty() && g.faces[1].empty());
  for (int k = 1; k < NZ; ++k)
    EXPECT_NEAR(g.faces[2][static_cast<std::size_t>(k)], 0.5 * (cm1CentreHeight(k - 1) + cm1CentreHeight(k)), 1e-2);
  EXPECT_NEAR(g.faces[2][0], cm1CentreHeight(0) - (g.faces[2][1] - cm1CentreHeight(0)), 1e-2);
}

TEST(SolverFile, WrfLevelsAreUsedWhenEveryColumnHasTheSame) {
  TempFolder tmp;
  const auto describe = [&](WrfLevels levels) {
    const fs::path dir = tmp.path() / std::to_string(static_cast<int>(levels));
    fs::create_directories(dir);
    return formats::SolverFile::open(writeWrf(dir, false, levels).string())->describe("QCLOUD");
  };
  const formats::GridDescription flat = describe(WrfLevels::Flat);
  ASSERT_EQ(flat.faces[2].size(), static_cast<std::size_t>(NZ + 1));
  for (int k = 0; k <= NZ; ++k) EXPECT_NEAR(flat.faces[2][static_cast<std::size_t>(k)], levelHeight(k), 0.05);
  EXPECT_THAT(flat.notes, ::testing::Contains(HasSubstr("the same in every column")));
  const formats::GridDescription terrain = describe(WrfLevels::Terrain);
  EXPECT_TRUE(terrain.faces[2].empty());
  EXPECT_THAT(terrain.notes, ::testing::Contains(HasSubstr("differ between columns")));
  EXPECT_THAT(describe(WrfLevels::None).notes, ::testing::Contains(HasSubstr("no PH/PHB")));
}

// A netCDF file written by the test: dimensions (name, length; 0 = the
// unlimited time), then `define` adds variables and attributes and `fill`
// writes values after nc_enddef.
using Dimensions = std::vector<std::pair<const char*, size_t>>;
using Definitions = std::function<void(int, const std::vector<int>&)>;

fs::path writeNetcdf(const fs::path& path, const Dimensions& dims, const Definitions& define,
                     const std::function<void(int)>& fill = [](int) {}) {
  const auto ok = [](int rc) { ASSERT_EQ(rc, NC_NOERR) << nc_strerror(rc); };
  int id = -1;
  ok(nc_create(path.c_str(), NC_CLOBBER | NC_NETCDF4, &id));
  std::vector<int> ids(dims.size());
  for (std::size_t d = 0; d < dims.size(); ++d) ok(nc_def_dim(id, dims[d].first, dims[d].second, &ids[d]));
  define(id, ids);
  ok(nc_enddef(id));
  fill(id);
  ok(nc_close(id));
  return path;
}

int defineVariable(int id, const char* name, nc_type type, const std::vector<int>& dims) {
  int var = -1;
  EXPECT_EQ(nc_def_var(id, name, type, static_cast<int>(dims.size()), dims.data(), &var), NC_NOERR);
  return var;
}

// CF's conventions: _FillValue, missing_value and values outside valid_range
// are missing (NaN); scale_factor and add_offset unpack the rest; cells never
// written hold the type's default fill, which is missing too.
TEST(SolverFile, NetcdfMissingValuesAndPackingFollowCf) {
  TempFolder tmp;
  const fs::path path = writeNetcdf(
      tmp.path() / "cf.nc", {{"z", 1}, {"y", 1}, {"x", 6}},
      [](int id, const std::vector<int>& d) {
        const int p = defineVariable(id, "p", NC_SHORT, d);
        const short fill = -1, missing = 7, range[2] = {0, 50};
        const double scale = 0.5, offset = 10;
        nc_put_att_short(id, p, "_FillValue", NC_SHORT, 1, &fill);
        nc_put_att_short(id, p, "missing_value", NC_SHORT, 1, &missing);
        nc_put_att_short(id, p, "valid_range", NC_SHORT, 2, range);
        nc_put_att_double(id, p, "scale_factor", NC_DOUBLE, 1, &scale);
        nc_put_att_double(id, p, "add_offset", NC_DOUBLE, 1, &offset);
        defineVariable(id, "f", NC_FLOAT, d);
      },
      [](int id) {
        const short p[6] = {0, 1, 50, 100, -1, 7};
        const float f[3] = {1, 2, 3};
        const size_t start[3] = {0, 0, 0}, half[3] = {1, 1, 3};
        nc_put_var_short(id, 0, p);
        nc_put_vara_float(id, 1, start, half, f);  // cells 3..5 keep the default fill
      });
  const auto file = formats::SolverFile::open(path.string());
  std::vector<float> cells;
  file->read("p", 0, {0, 0, 0}, {6, 1, 1}, 0, cells);
  ASSERT_EQ(cells.size(), 6u);
  EXPECT_FLOAT_EQ(cells[0], 10.0f);
  EXPECT_FLOAT_EQ(cells[1], 10.5f);
  EXPECT_FLOAT_EQ(cells[2], 35.0f);
  for (std::size_t i : {3u, 4u, 5u}) EXPECT_TRUE(std::isnan(cells[i])) << "cell " << i << " = " << cells[i];
  file->read("f", 0, {0, 0, 0}, {6, 1, 1}, 0, cells);
  EXPECT_EQ(cells[0], 1.0f);
  EXPECT_EQ(cells[2], 3.0f);
  for (std::size_t i : {3u, 4u, 5u}) EXPECT_TRUE(std::isnan(cells[i])) << "cell " << i << " = " << cells[i];
}

// Attributes and coordinates kiln cannot use are refused by file, variable
// and attribute, never read into a buffer of the wrong size or guessed.
TEST(SolverFile, NetcdfAttributesAndCoordinatesThatCannotBeUsedAreNamed) {
  TempFolder tmp;
  const Dimensions plain = {{"z", 2}, {"y", 2}, {"x", 3}};
  const auto describe = [&](const char* name, const Dimensions& dims, const Definitions& define,
                            const std::function<void(int)>& fill = [](int) {}) {
    return [&tmp, name, dims, define, fill] {
      formats::SolverFile::open(writeNetcdf(tmp.path() / name, dims, define, fill).string())->describe("q");
    };
  };
  KILN_EXPECT_THROW_WITH(describe("text.nc", plain, [](int id, const std::vector<int>& d) {
    nc_put_att_text(id, defineVariable(id, "q", NC_FLOAT, d), "_FillValue", 4, "none");
  })(), InvalidArgument, HasSubstr("text.nc: variable 'q': attribute _FillValue is text; expected a number"));
  KILN_EXPECT_THROW_WITH(describe("many.nc", plain, [](int id, const std::vector<int>& d) {
    const std::vector<float> values(17, 1.0f);
    nc_put_att_float(id, defineVariable(id, "q", NC_FLOAT, d), "missing_value", NC_FLOAT, 17, values.data());
  })(), InvalidArgument, HasSubstr("many.nc: variable 'q': attribute missing_value holds 17 values; expected 1 to 16"));
  KILN_EXPECT_THROW_WITH(describe("range.nc", plain, [](int id, const std::vector<int>& d) {
    const float range[2] = {5, 1};
    nc_put_att_float(id, defineVariable(id, "q", NC_FLOAT, d), "valid_range", NC_FLOAT, 2, range);
  })(), InvalidArgument, HasSubstr("range.nc: variable 'q': valid_range needs two values, the smaller first"));
  KILN_EXPECT_THROW_WITH(describe("scale.nc", plain, [](int id, const std::vector<int>& d) {
    const double scale = std::numeric_limits<double>::infinity();
    nc_put_att_double(id, defineVariable(id, "q", NC_FLOAT, d), "scale_factor", NC_DOUBLE, 1, &scale);
  })(), InvalidArgument, HasSubstr("scale.nc: variable 'q': scale_factor inf and add_offset 0; expected finite numbers"));
  KILN_EXPECT_THROW_WITH(describe("notimes.nc", {{"time", NC_UNLIMITED}, {"z", 2}, {"y", 2}, {"x", 3}},
                                  [](int id, const std::vector<int>& d) { defineVariable(id, "q", NC_FLOAT, d); })(),
                         InvalidArgument, HasSubstr("notimes.nc: variable 'q' has 0 times along time; expected 1 to"));
  const Dimensions wrf = {{"bottom_top", 2}, {"south_north", 2}, {"west_east", 3}};
  KILN_EXPECT_THROW_WITH(describe("dx.nc", wrf, [](int id, const std::vector<int>& d) {
    defineVariable(id, "q", NC_FLOAT, d);
    const float dx = 0, dy = 500;
    nc_put_att_float(id, NC_GLOBAL, "DX", NC_FLOAT, 1, &dx);
    nc_put_att_float(id, NC_GLOBAL, "DY", NC_FLOAT, 1, &dy);
  })(), InvalidArgument, HasSubstr("dx.nc: global attribute DX is 0; expected a cell size in metres above 0"));
  const Dimensions cm1 = {{"nk", 2}, {"nj", 2}, {"ni", 3}};
  KILN_EXPECT_THROW_WITH(describe("falling.nc", cm1, [](int id, const std::vector<int>& d) {
    defineVariable(id, "q", NC_FLOAT, d);
    defineVariable(id, "xh", NC_DOUBLE, {d[2]});
  }, [](int id) {
    const double x[3] = {0, 2, 1};
    nc_put_var_double(id, 1, x);
  })(), InvalidArgument, HasSubstr("falling.nc: coordinate xh is 1 at index 2 after 2; expected finite values rising"));
  KILN_EXPECT_THROW_WITH(describe("flat.nc", cm1, [](int id, const std::vector<int>& d) {
    defineVariable(id, "q", NC_FLOAT, d);
    defineVariable(id, "xh", NC_DOUBLE, {d[1], d[2]});
  })(), InvalidArgument, HasSubstr("flat.nc: coordinate xh has 2 dimension(s) of 0 values; expected one of 3"));
}

// An HDF5 file holding /q (z, y, x) = (1, 1, 4) of `type` with the values
// 1..4, and `decorate` adding attributes to it.
fs::path writeHdf5Dataset(const fs::path& path, hid_t type, const std::function<void(hid_t)>& decorate) {
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  const hsize_t dims[3] = {1, 1, 4};
  const hid_t space = H5Screate_simple(3, dims, nullptr);
  const hid_t data = H5Dcreate2(file, "q", type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (H5Tget_class(type) == H5T_FLOAT) {
    const float v[4] = {1, 2, 3, 4};
    H5Dwrite(data, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v);
  }
  decorate(data);
  H5Dclose(data);
  H5Sclose(space);
  H5Fclose(file);
  return path;
}

void addAttribute(hid_t data, const char* name, hid_t type, hsize_t count, const void* values) {
  const hid_t space = H5Screate_simple(1, &count, nullptr);
  const hid_t attr = H5Acreate2(data, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(attr, type, values);
  H5Aclose(attr);
  H5Sclose(space);
}

TEST(SolverFile, Hdf5MissingValuesAreNaNAndUnusableAttributesAreNamed) {
  TempFolder tmp;
  const fs::path good = writeHdf5Dataset(tmp.path() / "good.h5", H5T_NATIVE_FLOAT, [](hid_t data) {
    const double missing[2] = {2, 4};
    const int fill = 3;
    addAttribute(data, "missing_value", H5T_NATIVE_DOUBLE, 2, missing);
    addAttribute(data, "_FillValue", H5T_NATIVE_INT, 1, &fill);
  });
  std::vector<float> cells;
  formats::SolverFile::open(good.string() + ":/q")->read("q", 0, {0, 0, 0}, {4, 1, 1}, 0, cells);
  ASSERT_EQ(cells.size(), 4u);
  EXPECT_EQ(cells[0], 1.0f);
  for (std::size_t i : {1u, 2u, 3u}) EXPECT_TRUE(std::isnan(cells[i])) << "cell " << i << " = " << cells[i];

  const auto open = [&](const char* name, hid_t type, const std::function<void(hid_t)>& decorate) {
    return [&tmp, name, type, decorate] {
      formats::SolverFile::open(writeHdf5Dataset(tmp.path() / name, type, decorate).string() + ":/q");
    };
  };
  const hid_t text = H5Tcopy(H5T_C_S1);
  H5Tset_size(text, 4);
  KILN_EXPECT_THROW_WITH(open("textfill.h5", H5T_NATIVE_FLOAT, [&](hid_t data) {
    addAttribute(data, "_FillValue", text, 1, "none");
  })(), InvalidArgument, HasSubstr("textfill.h5:/q: attribute _FillValue holds strings; expected a number"));
  KILN_EXPECT_THROW_WITH(open("twofills.h5", H5T_NATIVE_FLOAT, [](hid_t data) {
    const float fills[2] = {1, 2};
    addAttribute(data, "_FillValue", H5T_NATIVE_FLOAT, 2, fills);
  })(), InvalidArgument, HasSubstr("twofills.h5:/q: attribute _FillValue holds 2 values; expected one"));
  KILN_EXPECT_THROW_WITH(open("strings.h5", text, [](hid_t) {})(), InvalidArgument,
                         HasSubstr("strings.h5:/q: dataset holds strings; expected integers or floating-point numbers"));
  H5Tclose(text);
}

// A grid of 4 x 3 x 2 cells whose value is the cell's x index, counting
// how often it is described.
class CountingFile final : public formats::SolverFile {
 public:
  CountingFile() : SolverFile("counting") {}
  mutable int described = 0;
  std::vector<std::string> variables() const override { return {"q"}; }
  formats::GridDescription describe(const std::string&) const override {
    ++described;
    formats::GridDescription g;
    g.cells = {4, 3, 2};
    return g;
  }

 protected:
  void readCentred(const std::string&, int, std::array<std::int64_t, 3> lo, std::array<std::int64_t, 3> hi,
                   std::vector<float>& out) const override {
    out.clear();
    for (std::int64_t k = lo[2]; k < hi[2]; ++k)
      for (std::int64_t j = lo[1]; j < hi[1]; ++j)
        for (std::int64_t i = lo[0]; i < hi[0]; ++i) out.push_back(static_cast<float>(i));
  }
};

// Bricks read through one description per expression (describing a WRF
// file reads its whole geopotential), and a brick of no cells is refused.
TEST(SolverFile, EveryBrickReadsThroughOneDescription) {
  CountingFile file;
  std::vector<float> cells;
  for (std::int64_t x = 0; x < 4; ++x) {
    file.read("q", 0, {x, 0, 0}, {1, 3, 2}, 1, cells);
    ASSERT_EQ(cells.size(), 3u * 5u * 4u);
    EXPECT_EQ(cells[1 + 3 * (1 + 5 * 1)], static_cast<float>(x));
    EXPECT_EQ(cells[0], static_cast<float>(std::max<std::int64_t>(x - 1, 0)));  // the ghost repeats the edge
  }
  file.read("q+q", 0, {0, 0, 0}, {4, 3, 2}, 0, cells);
  EXPECT_EQ(cells[3], 6.0f);
  EXPECT_EQ(file.described, 2);
  KILN_EXPECT_THROW_WITH(file.read("q", 0, {0, 0, 0}, {4, 0, 2}, 0, cells), InvalidArgument,
                         HasSubstr("counting: 'q': a brick of 0 cells with 0 ghosts along y of a grid of 3"));
}

}  // namespace
}  // namespace kiln::formats
