// SPDX-License-Identifier: Apache-2.0
// Solver output as kiln bricks: a variable (or a derived expression) of a
// netCDF file in WRF, CM1 or plain layout, or an HDF5 dataset, read one
// brick at a time (a hyperslab plus ghost cells), brought to cell centres.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace kiln::formats {

// Where the data's axes point: HDF5 datasets written as v[z][y][x] (C) or
// listed with x first (Fortran-style dimension order).
enum class ArrayOrder { C, Fortran };

struct GridDescription {
  std::string conventions;              // "WRF", "CM1", "netCDF", "HDF5"
  std::array<std::int64_t, 3> cells{};  // cell-centred nx, ny, nz
  std::array<double, 3> spacing{1, 1, 1};  // world size of a cell (m for WRF/CM1)
  int times = 1;
  // Stretched axes: the positions of the cells' faces (cells + 1 values,
  // metres; CM1 xf/yf/zf, or midway between xh/yh/zh; WRF's levels when
  // they are the same in every column); empty for a uniform axis.
  std::array<std::vector<double>, 3> faces;
  std::vector<std::string> notes;       // what was assumed, e.g. "zh is stretched ..."
};

class SolverFile {
 public:
  // FILE.nc (netCDF-3/4), or FILE.h5:/group/dataset. Throws IoError/FormatError naming the file.
  static std::unique_ptr<SolverFile> open(const std::string& spec, ArrayOrder order = ArrayOrder::C);
  virtual ~SolverFile() = default;

  const std::string& path() const { return path_; }
  // Names a user can pass to --var (variables with three spatial dimensions).
  virtual std::vector<std::string> variables() const = 0;

  // The grid an expression lives on: a variable, a sum "A+B+C", or
  // "speed(U,V[,W])" (alias "wind"). Staggered variables count as centred.
  // Throws InvalidArgument naming the file and listing the variables.
  virtual GridDescription describe(const std::string& expression) const = 0;

  // Cells [origin - ghost, origin + size + ghost) of the expression at `time`,
  // x fastest, as float. Cells beyond the grid repeat its edge cells; fill or
  // missing values and NaN come back as NaN.
  void read(const std::string& expression, int time, std::array<std::int64_t, 3> origin,
            std::array<int, 3> size, int ghost, std::vector<float>& out) const;

 protected:
  explicit SolverFile(std::string path) : path_(std::move(path)) {}
  // One plain variable's centred cells over the clamped box [lo, hi) per axis.
  virtual void readCentred(const std::string& variable, int time, std::array<std::int64_t, 3> lo,
                           std::array<std::int64_t, 3> hi, std::vector<float>& out) const = 0;

  std::string path_;

 private:
  GridDescription describedOnce(const std::string& expression) const;
  mutable std::mutex describedMutex_;
  mutable std::map<std::string, GridDescription> described_;
};

// Writes small files in WRF and CM1 layouts with a known field, for tests and
// the README example (synthetic, like a solver's output).
struct SyntheticStorm {
  int nx = 40, ny = 32, nz = 16, times = 2;
  double dx = 1000;  // m
};
void writeWrfExample(const std::string& path, const SyntheticStorm& storm);
void writeCm1Example(const std::string& path, const SyntheticStorm& storm);

}  // namespace kiln::formats
