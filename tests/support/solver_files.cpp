// SPDX-License-Identifier: Apache-2.0
#include "solver_files.h"

#include <hdf5.h>
#include <netcdf.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace kiln::testing {
namespace fs = std::filesystem;
namespace {

void ok(int rc) {
  if (rc != NC_NOERR) throw std::runtime_error(std::string("netCDF: ") + nc_strerror(rc));
}

// A WRF-layout file: QCLOUD is 1 at (BI, BJ, BK) at time 1 and 0 elsewhere;
// U (west_east_stag) is i at face i; a 2-D variable; a _FillValue'd QRAIN.
}  // namespace

double levelHeight(int k) {
  double z = 0;
  for (int i = 0; i < k; ++i) z += 500.0 * (1 + 0.1 * i);
  return z;
}

double cm1CentreHeight(int k) { return 500.0 * (k + 0.5) * (1 + 0.1 * k); }

fs::path writeWrf(const fs::path& dir, bool cm1, WrfLevels levels) {
  const fs::path path = dir / (cm1 ? "cm1out.nc" : "wrfout.nc");
  int id, t, z, y, x, xs, zs, qc, u, hgt, qr, xh, yh, zh, ph = -1, phb = -1;
  ok(nc_create(path.c_str(), NC_CLOBBER | NC_NETCDF4, &id));
  ok(nc_def_dim(id, cm1 ? "time" : "Time", NC_UNLIMITED, &t));
  ok(nc_def_dim(id, cm1 ? "nk" : "bottom_top", NZ, &z));
  ok(nc_def_dim(id, cm1 ? "nj" : "south_north", NY, &y));
  ok(nc_def_dim(id, cm1 ? "ni" : "west_east", NX, &x));
  ok(nc_def_dim(id, cm1 ? "nip1" : "west_east_stag", NX + 1, &xs));
  ok(nc_def_dim(id, cm1 ? "nkp1" : "bottom_top_stag", NZ + 1, &zs));
  const int d4[4] = {t, z, y, x}, d4s[4] = {t, z, y, xs}, d3[3] = {t, y, x}, d4w[4] = {t, zs, y, x};
  if (!cm1 && levels != WrfLevels::None) {
    ok(nc_def_var(id, "PH", NC_FLOAT, 4, d4w, &ph));
    ok(nc_def_var(id, "PHB", NC_FLOAT, 4, d4w, &phb));
  }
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
  if (ph >= 0) {
    // Geopotential = g z: PHB the levels, PH a perturbation (terrain: a hill in x).
    std::vector<float> base((NZ + 1) * NY * NX), perturbation((NZ + 1) * NY * NX);
    for (int k = 0; k <= NZ; ++k)
      for (int j = 0; j < NY; ++j)
        for (int i = 0; i < NX; ++i) {
          const auto at = static_cast<std::size_t>(i + NX * (j + NY * k));
          base[at] = static_cast<float>(9.81 * levelHeight(k));
          perturbation[at] = levels == WrfLevels::Terrain ? static_cast<float>(9.81 * 40.0 * i * (NZ - k) / NZ) : 0.0f;
        }
    for (int time = 0; time < NT; ++time) {
      const size_t start[4] = {static_cast<size_t>(time), 0, 0, 0}, count[4] = {1, NZ + 1, NY, NX};
      ok(nc_put_vara_float(id, phb, start, count, base.data()));
      ok(nc_put_vara_float(id, ph, start, count, perturbation.data()));
    }
  }
  if (cm1) {
    std::vector<float> cx(NX), cy(NY), cz(NZ);
    for (int i = 0; i < NX; ++i) cx[static_cast<std::size_t>(i)] = 0.5f * (static_cast<float>(i) + 0.5f);
    for (int j = 0; j < NY; ++j) cy[static_cast<std::size_t>(j)] = 0.5f * (static_cast<float>(j) + 0.5f);
    for (int k = 0; k < NZ; ++k) cz[static_cast<std::size_t>(k)] = static_cast<float>(cm1CentreHeight(k) / 1000);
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

}  // namespace kiln::testing
