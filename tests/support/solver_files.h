// SPDX-License-Identifier: Apache-2.0
// Small solver files written with the real libraries for the tests: a
// WRF- or CM1-layout netCDF file and an HDF5 dataset holding one bright cell
// at a known place, staggered U, a 2-D variable and a _FillValue'd QRAIN.
#pragma once

#include <filesystem>

namespace kiln::testing {

inline constexpr int NX = 12, NY = 8, NZ = 6, NT = 2;
inline constexpr int BI = 7, BJ = 2, BK = 3;  // the bright cell

// WRF's levels: none (no PH/PHB), the same stretched levels in every column,
// or levels that follow terrain (differ between columns).
enum class WrfLevels { None, Flat, Terrain };

// The w-level heights (m) of the Flat levels, and of CM1's stretched zh
// (cell centres, m): 500 m cells growing by 10% per level.
double levelHeight(int k);
double cm1CentreHeight(int k);

// QCLOUD (CM1: qc) is 1 at (BI, BJ, BK) at time 1 and 0 elsewhere; U
// (west_east_stag) is i at face i; HGT is 2-D; QRAIN is all _FillValue.
std::filesystem::path writeWrf(const std::filesystem::path& dir, bool cm1 = false, WrfLevels levels = WrfLevels::None);
// The same bright cell in /fields/density, rank 4, in C or Fortran dimension order.
std::filesystem::path writeHdf5(const std::filesystem::path& dir, bool fortran);

}  // namespace kiln::testing
