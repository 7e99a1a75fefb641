// SPDX-License-Identifier: Apache-2.0
// Small synthetic files in real WRF and CM1 layouts, written with netCDF-C:
// a towering cloud (QCLOUD, QRAIN) that grows with time, a rotating wind
// (U, V, W on their staggered grids), and a _FillValue'd corner.
#include <netcdf.h>

#include <cmath>
#include <vector>

#include <fmt/format.h>

#include "kiln/core/atomic_file.h"
#include "kiln/core/error.h"
#include "kiln/formats/solver_file.h"

namespace kiln::formats {
namespace {

void check(int rc, const std::string& path) {
  if (rc != NC_NOERR) throw IoError(fmt::format("{}: netCDF: {}", path, nc_strerror(rc)));
}

// Cloud water of the storm at cell (i, j, k) of an nx x ny x nz grid at time t.
float cloud(const SyntheticStorm& s, double i, double j, double k, int t) {
  const double x = (i + 0.5) / s.nx - 0.5, y = (j + 0.5) / s.ny - 0.5, z = (k + 0.5) / s.nz;
  const double top = 0.5 + 0.12 * t;  // the tower grows with time
  const double r = std::sqrt(x * x + y * y) / (0.07 + 0.05 * z);
  // Bubbly turrets: a lumpy radius that drifts with time.
  const double lumps = 0.8 + 0.2 * std::sin(23 * x + 3 * t) * std::sin(19 * y - 2 * t) * std::sin(17 * z);
  const double tower = std::exp(-r * r / lumps) * (z < top ? 1.0 : std::exp(-(z - top) * (z - top) / 0.004));
  const double spread = 0.02 + 0.02 * t;
  const double anvil = std::exp(-std::pow((z - top) / 0.05, 2)) * std::exp(-((x - 0.08) * (x - 0.08) + y * y) / spread);
  return static_cast<float>(1e-3 * std::max(tower, 0.8 * anvil) * (z > 0.08 ? 1.0 : z / 0.08));
}

struct Writer {
  std::string path;
  int id = -1;
  void def(const char* name, const std::vector<int>& dims, int& var) {
    check(nc_def_var(id, name, NC_FLOAT, static_cast<int>(dims.size()), dims.data(), &var), path);
  }
};

void writeStorm(const std::string& path, const SyntheticStorm& s, bool wrf) {
  Writer w{path};
  check(nc_create(path.c_str(), NC_CLOBBER | NC_NETCDF4, &w.id), path);
  int t, z, y, x, zs, ys, xs;
  check(nc_def_dim(w.id, wrf ? "Time" : "time", NC_UNLIMITED, &t), path);
  check(nc_def_dim(w.id, wrf ? "bottom_top" : "nk", static_cast<size_t>(s.nz), &z), path);
  check(nc_def_dim(w.id, wrf ? "south_north" : "nj", static_cast<size_t>(s.ny), &y), path);
  check(nc_def_dim(w.id, wrf ? "west_east" : "ni", static_cast<size_t>(s.nx), &x), path);
  check(nc_def_dim(w.id, wrf ? "bottom_top_stag" : "nkp1", static_cast<size_t>(s.nz + 1), &zs), path);
  check(nc_def_dim(w.id, wrf ? "south_north_stag" : "njp1", static_cast<size_t>(s.ny + 1), &ys), path);
  check(nc_def_dim(w.id, wrf ? "west_east_stag" : "nip1", static_cast<size_t>(s.nx + 1), &xs), path);
  int qc, qr, u, v, ww, xh = -1, yh = -1, zh = -1;
  const char* qcName = wrf ? "QCLOUD" : "qc";
  const char* qrName = wrf ? "QRAIN" : "qr";
  w.def(qcName, {t, z, y, x}, qc);
  w.def(qrName, {t, z, y, x}, qr);
  w.def(wrf ? "U" : "u", {t, z, y, xs}, u);
  w.def(wrf ? "V" : "v", {t, z, ys, x}, v);
  w.def(wrf ? "W" : "w", {t, zs, y, x}, ww);
  const float fill = -999.0f;
  check(nc_put_att_float(w.id, qr, "_FillValue", NC_FLOAT, 1, &fill), path);
  if (wrf) {
    const float dx = static_cast<float>(s.dx);
    check(nc_put_att_float(w.id, NC_GLOBAL, "DX", NC_FLOAT, 1, &dx), path);
    check(nc_put_att_float(w.id, NC_GLOBAL, "DY", NC_FLOAT, 1, &dx), path);
    check(nc_put_att_text(w.id, NC_GLOBAL, "TITLE", 28, " OUTPUT FROM WRF V4.4 MODEL"), path);
  } else {
    w.def("xh", {x}, xh);
    w.def("yh", {y}, yh);
    w.def("zh", {z}, zh);
    for (int c : {xh, yh, zh}) check(nc_put_att_text(w.id, c, "units", 2, "km"), path);
  }
  check(nc_enddef(w.id), path);

  const auto put = [&](int var, int time, int nx, int ny, int nz, auto value) {
    std::vector<float> data(static_cast<std::size_t>(nx) * ny * nz);
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) data[static_cast<std::size_t>(i + nx * (j + ny * k))] = value(i, j, k);
    const size_t start[4] = {static_cast<size_t>(time), 0, 0, 0};
    const size_t count[4] = {1, static_cast<size_t>(nz), static_cast<size_t>(ny), static_cast<size_t>(nx)};
    check(nc_put_vara_float(w.id, var, start, count, data.data()), path);
  };
  for (int time = 0; time < s.times; ++time) {
    put(qc, time, s.nx, s.ny, s.nz, [&](int i, int j, int k) { return cloud(s, i, j, k, time); });
    put(qr, time, s.nx, s.ny, s.nz, [&](int i, int j, int k) {
      if (i < 2 && j < 2 && k < 2) return fill;  // a missing corner
      return 0.5f * cloud(s, i, j, k + 3, time);
    });
    // Faces: u at i - 0.5, v at j - 0.5, w at k - 0.5; a vortex around the storm.
    put(u, time, s.nx + 1, s.ny, s.nz, [&](int i, int j, int) { return -10.0f * ((j + 0.5f) / s.ny - 0.5f) + 0.0f * i; });
    put(v, time, s.nx, s.ny + 1, s.nz, [&](int i, int, int) { return 10.0f * ((i + 0.5f) / s.nx - 0.5f); });
    put(ww, time, s.nx, s.ny, s.nz + 1, [&](int i, int j, int k) { return 5.0f * cloud(s, i, j, k, time) / 1e-3f; });
  }
  if (!wrf) {
    std::vector<float> cx(static_cast<std::size_t>(s.nx)), cy(static_cast<std::size_t>(s.ny)), cz(static_cast<std::size_t>(s.nz));
    for (int i = 0; i < s.nx; ++i) cx[static_cast<std::size_t>(i)] = static_cast<float>((i + 0.5) * s.dx / 1000);
    for (int j = 0; j < s.ny; ++j) cy[static_cast<std::size_t>(j)] = static_cast<float>((j + 0.5) * s.dx / 1000);
    // A stretched vertical grid, as CM1 often has.
    for (int k = 0; k < s.nz; ++k) cz[static_cast<std::size_t>(k)] = static_cast<float>((k + 0.5) * s.dx / 1000 * (1 + 0.02 * k));
    check(nc_put_var_float(w.id, xh, cx.data()), path);
    check(nc_put_var_float(w.id, yh, cy.data()), path);
    check(nc_put_var_float(w.id, zh, cz.data()), path);
  }
  check(nc_close(w.id), path);
}

// Written to a temporary and published whole, like every kiln output.
void writeExample(const std::string& path, const SyntheticStorm& storm, bool wrf) {
  AtomicFile file(path);
  writeStorm(file.temporaryPath().string(), storm, wrf);
  file.commit();
}

}  // namespace

void writeWrfExample(const std::string& path, const SyntheticStorm& storm) { writeExample(path, storm, true); }
void writeCm1Example(const std::string& path, const SyntheticStorm& storm) { writeExample(path, storm, false); }

}  // namespace kiln::formats
