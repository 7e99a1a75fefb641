// SPDX-License-Identifier: Apache-2.0
// Small solver files written with the real libraries for the tests: a
// WRF- or CM1-layout netCDF file and an HDF5 dataset holding one bright cell
// at a known place, staggered U, a 2-D variable and a _FillValue'd QRAIN.
#pragma once

#include <filesystem>

namespace kiln::testing {

inline constexpr int NX = 12, NY = 8, NZ = 6, NT = 2;
inline constexpr int BI = 7, BJ = 2, BK = 3;  // the bright cell

// QCLOUD (CM1: qc) is 1 at (BI, BJ, BK) at time 1 and 0 elsewhere; U
// (west_east_stag) is i at face i; HGT is 2-D; QRAIN is all _FillValue.
std::filesystem::path writeWrf(const std::filesystem::path& dir, bool cm1 = false);
// The same bright cell in /fields/density, rank 4, in C or Fortran dimension order.
std::filesystem::path writeHdf5(const std::filesystem::path& dir, bool fortran);

}  // namespace kiln::testing
