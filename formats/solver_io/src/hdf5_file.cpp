// SPDX-License-Identifier: Apache-2.0
// Plain HDF5 datasets (FILE.h5:/group/dataset) of rank 3 (z, y, x) or 4
// (time, z, y, x), or with x first when written in Fortran dimension order.
// Uses only HDF5 calls that are the same in 1.10, 1.12 and 1.14.
#include <hdf5.h>
#include <unistd.h>

#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "kiln/core/error.h"
#include "solver_file_detail.h"

namespace kiln::formats::detail {
namespace {

// HDF5 handles, closed on scope exit.
struct Handle {
  hid_t id;
  herr_t (*close)(hid_t);
  ~Handle() {
    if (id >= 0) close(id);
  }
};

class Hdf5File final : public SolverFile {
 public:
  Hdf5File(const std::string& path, const std::string& dataset, ArrayOrder order)
      : SolverFile(path), dataset_(dataset), order_(order) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors become exceptions, not stderr noise
    if (H5Fis_hdf5(path.c_str()) <= 0) throw FormatError(fmt::format("{}: not an HDF5 file", path));
    file_ = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (file_ < 0) throw IoError(fmt::format("{}: cannot open HDF5 file", path));
    data_ = H5Dopen2(file_, dataset.c_str(), H5P_DEFAULT);
    if (data_ < 0) throw InvalidArgument(fmt::format("{}: no dataset '{}'", path, dataset));
    Handle space{H5Dget_space(data_), H5Sclose};
    rank_ = H5Sget_simple_extent_ndims(space.id);
    if (rank_ != 3 && rank_ != 4)
      throw InvalidArgument(fmt::format("{}:{}: dataset has rank {}; expected 3 (z, y, x) or 4 (time, z, y, x)", path,
                                        dataset, rank_));
    H5Sget_simple_extent_dims(space.id, dims_, nullptr);
    checkHoldsNumbers();
    checkExtents();
    for (double v : numbers("_FillValue", 1)) fills_.push_back(static_cast<float>(v));
    for (double v : numbers("missing_value", 16)) fills_.push_back(static_cast<float>(v));
  }
  ~Hdf5File() override {
    if (data_ >= 0) H5Dclose(data_);
    if (file_ >= 0) H5Fclose(file_);
  }

  std::vector<std::string> variables() const override { return {dataset_}; }

  GridDescription describe(const std::string& expression) const override {
    for (const std::string& v : parseExpression(expression).variables)
      if (v != dataset_ && v != dataset_.substr(dataset_.find_last_of('/') + 1))
        throw InvalidArgument(fmt::format("{}: an HDF5 source holds one dataset ({}); --var '{}' names {}", path_,
                                          dataset_, expression, v));
    GridDescription g;
    g.conventions = "HDF5";
    const int t = rank_ == 4 ? 1 : 0;
    for (int a = 0; a < 3; ++a)
      g.cells[static_cast<std::size_t>(a)] =
          static_cast<std::int64_t>(order_ == ArrayOrder::C ? dims_[t + 2 - a] : dims_[a]);
    g.times = rank_ == 4 ? static_cast<int>(order_ == ArrayOrder::C ? dims_[0] : dims_[3]) : 1;
    g.notes.push_back("HDF5 dataset: cells of 1 (set --spacing DX,DY,DZ)");
    return g;
  }

 protected:
  void readCentred(const std::string&, int time, std::array<std::int64_t, 3> lo, std::array<std::int64_t, 3> hi,
                   std::vector<float>& out) const override {
    hsize_t start[4] = {}, count[4] = {1, 1, 1, 1};
    const int t = rank_ == 4 ? 1 : 0;
    std::array<hsize_t, 3> n{};
    for (int a = 0; a < 3; ++a) n[static_cast<std::size_t>(a)] = static_cast<hsize_t>(hi[a] - lo[a]);
    if (order_ == ArrayOrder::C) {
      if (rank_ == 4) start[0] = static_cast<hsize_t>(time);
      for (int a = 0; a < 3; ++a) {
        start[t + 2 - a] = static_cast<hsize_t>(lo[a]);
        count[t + 2 - a] = n[static_cast<std::size_t>(a)];
      }
    } else {
      for (int a = 0; a < 3; ++a) {
        start[a] = static_cast<hsize_t>(lo[a]);
        count[a] = n[static_cast<std::size_t>(a)];
      }
      if (rank_ == 4) start[3] = static_cast<hsize_t>(time);
    }
    Handle file{H5Dget_space(data_), H5Sclose};
    H5Sselect_hyperslab(file.id, H5S_SELECT_SET, start, nullptr, count, nullptr);
    Handle memory{H5Screate_simple(rank_, count, nullptr), H5Sclose};
    std::vector<float> raw(static_cast<std::size_t>(n[0] * n[1] * n[2]));
    if (H5Dread(data_, H5T_NATIVE_FLOAT, memory.id, file.id, H5P_DEFAULT, raw.data()) < 0)
      throw IoError(fmt::format("{}: cannot read {} (time {})", path_, dataset_, time));
    if (order_ == ArrayOrder::Fortran) {  // the selection arrives z fastest: transpose to x fastest
      std::vector<float> t2(raw.size());
      for (hsize_t i = 0; i < n[0]; ++i)
        for (hsize_t j = 0; j < n[1]; ++j)
          for (hsize_t k = 0; k < n[2]; ++k) t2[i + n[0] * (j + n[1] * k)] = raw[k + n[2] * (j + n[1] * i)];
      raw = std::move(t2);
    }
    for (float& v : raw)
      for (float f : fills_)
        if (v == f) v = std::numeric_limits<float>::quiet_NaN();
    out = std::move(raw);
  }

 private:
  std::string subject() const { return fmt::format("{}:{}", path_, dataset_); }

  // Strings, compounds and references cannot become cell values.
  void checkHoldsNumbers() const {
    Handle type{H5Dget_type(data_), H5Tclose};
    const H5T_class_t c = H5Tget_class(type.id);
    if (c != H5T_INTEGER && c != H5T_FLOAT)
      throw InvalidArgument(fmt::format("{}: dataset holds {}; expected integers or floating-point numbers", subject(),
                                        typeClassName(c)));
  }

  void checkExtents() const {
    for (int d = 0; d < rank_; ++d)
      if (dims_[d] < 1 || dims_[d] > static_cast<hsize_t>(std::numeric_limits<std::int64_t>::max()))
        throw InvalidArgument(fmt::format("{}: dataset dimension {} has {} values; expected at least 1", subject(), d,
                                          dims_[d]));
    const hsize_t times = rank_ == 4 ? (order_ == ArrayOrder::C ? dims_[0] : dims_[3]) : 1;
    if (times > static_cast<hsize_t>(std::numeric_limits<int>::max()))
      throw InvalidArgument(fmt::format("{}: dataset has {} times; expected at most {}", subject(), times,
                                        std::numeric_limits<int>::max()));
  }

  // A numeric attribute's 1..most values (none when absent), refused by name
  // when it is text or another shape, so a file's count is never trusted.
  std::vector<double> numbers(const char* name, hssize_t most) const {
    if (H5Aexists(data_, name) <= 0) return {};
    Handle attr{H5Aopen(data_, name, H5P_DEFAULT), H5Aclose};
    Handle type{H5Aget_type(attr.id), H5Tclose};
    Handle space{H5Aget_space(attr.id), H5Sclose};
    const H5T_class_t c = H5Tget_class(type.id);
    if (c != H5T_INTEGER && c != H5T_FLOAT)
      throw InvalidArgument(fmt::format("{}: attribute {} holds {}; expected a number", subject(), name, typeClassName(c)));
    const hssize_t count = H5Sget_simple_extent_npoints(space.id);
    if (count < 1 || count > most)
      throw InvalidArgument(fmt::format("{}: attribute {} holds {} values; expected {}", subject(), name, count,
                                        most == 1 ? "one" : fmt::format("1 to {}", most)));
    std::vector<double> values(static_cast<std::size_t>(count));
    if (H5Aread(attr.id, H5T_NATIVE_DOUBLE, values.data()) < 0)
      throw InvalidArgument(fmt::format("{}: attribute {} cannot be read as numbers", subject(), name));
    return values;
  }

  static const char* typeClassName(H5T_class_t c) {
    switch (c) {
      case H5T_STRING: return "strings";
      case H5T_COMPOUND: return "compound records";
      case H5T_ENUM: return "enumerations";
      case H5T_ARRAY: return "arrays";
      case H5T_VLEN: return "variable-length sequences";
      case H5T_REFERENCE: return "references";
      case H5T_OPAQUE: return "opaque bytes";
      case H5T_BITFIELD: return "bit fields";
      default: return "values of an unknown type";
    }
  }

  std::string dataset_;
  ArrayOrder order_;
  hid_t file_ = -1, data_ = -1;
  int rank_ = 0;
  hsize_t dims_[4] = {};
  std::vector<float> fills_;
};

}  // namespace

std::unique_ptr<SolverFile> openHdf5(const std::string& path, const std::string& dataset, ArrayOrder order) {
  return std::make_unique<Hdf5File>(path, dataset, order);
}

}  // namespace kiln::formats::detail

namespace kiln::formats {

std::unique_ptr<SolverFile> SolverFile::open(const std::string& spec, ArrayOrder order) {
  const std::size_t colon = spec.find(":/");
  const std::string path = colon == std::string::npos ? spec : spec.substr(0, colon);
  if (::access(path.c_str(), R_OK) != 0) throw IoError(fmt::format("{}: no such file (or not readable)", path));
  if (colon != std::string::npos) return detail::openHdf5(path, spec.substr(colon + 1), order);
  const std::string ext = path.size() > 3 ? path.substr(path.find_last_of('.') + 1) : "";
  if ((ext == "h5" || ext == "hdf5") && H5Fis_hdf5(path.c_str()) > 0) {
    // A netCDF-4 file is HDF5 too; try netCDF first, then say what HDF5 needs.
    try {
      return detail::openNetcdf(path);
    } catch (const Error&) {
      throw InvalidArgument(fmt::format("{}: an HDF5 file; name the dataset as {}:/group/dataset", path, path));
    }
  }
  return detail::openNetcdf(path);
}

}  // namespace kiln::formats
