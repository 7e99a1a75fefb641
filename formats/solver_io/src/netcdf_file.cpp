// SPDX-License-Identifier: Apache-2.0
// netCDF-3/4 solver output: WRF (Time, bottom_top, south_north, west_east,
// staggered *_stag dimensions), CM1 (time, nk, nj, ni / zh, yh, xh; staggered
// nip1, njp1, nkp1) and plain files (the last three dimensions are z, y, x).
#include <netcdf.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <optional>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "kiln/core/error.h"
#include "solver_file_detail.h"

namespace kiln::formats::detail {
namespace {

class NetcdfFile final : public SolverFile {
 public:
  explicit NetcdfFile(const std::string& path) : SolverFile(path) {
    const int rc = nc_open(path.c_str(), NC_NOWRITE, &id_);
    if (rc != NC_NOERR) {
      if (rc == NC_ENOTNC || rc == NC_EHDFERR)
        throw FormatError(fmt::format("{}: not a netCDF file ({})", path, nc_strerror(rc)));
      throw IoError(fmt::format("{}: cannot open: {}", path, nc_strerror(rc)));
    }
    int ndims = 0, nvars = 0;
    nc_inq(id_, &ndims, &nvars, nullptr, nullptr);
    for (int d = 0; d < ndims; ++d) {
      char name[NC_MAX_NAME + 1];
      size_t length = 0;
      nc_inq_dim(id_, d, name, &length);
      dims_[name] = static_cast<std::int64_t>(length);
    }
    if (dims_.count("west_east") && dims_.count("south_north") && dims_.count("bottom_top")) {
      conventions_ = "WRF";
      mass_ = {dims_["west_east"], dims_["south_north"], dims_["bottom_top"]};
    } else if (dims_.count("ni") && dims_.count("nj") && dims_.count("nk")) {
      conventions_ = "CM1";
      mass_ = {dims_["ni"], dims_["nj"], dims_["nk"]};
    } else {
      conventions_ = "netCDF";
    }
  }
  ~NetcdfFile() override { nc_close(id_); }

  std::vector<std::string> variables() const override {
    std::vector<std::string> names;
    int nvars = 0;
    nc_inq_nvars(id_, &nvars);
    for (int v = 0; v < nvars; ++v) {
      char name[NC_MAX_NAME + 1];
      nc_inq_varname(id_, v, name);
      if (spatialDims(v) == 3) names.push_back(name);
    }
    return names;
  }

  GridDescription describe(const std::string& expression) const override {
    const Expression e = parseExpression(expression);
    GridDescription g;
    g.conventions = conventions_;
    std::array<std::int64_t, 3> cells{};
    for (const std::string& v : e.variables) {
      const Layout l = layoutOf(v);
      if (cells[0] == 0) {
        cells = l.centred;
        g.times = l.times;
      } else if (cells != l.centred) {
        throw InvalidArgument(fmt::format("{}: --var '{}': {} has {}x{}x{} cells but {} has {}x{}x{}", path_, expression,
                                          v, l.centred[0], l.centred[1], l.centred[2], e.variables.front(), cells[0],
                                          cells[1], cells[2]));
      }
    }
    g.cells = cells;
    spacing(g);
    return g;
  }

 protected:
  void readCentred(const std::string& variable, int time, std::array<std::int64_t, 3> lo,
                   std::array<std::int64_t, 3> hi, std::vector<float>& out) const override {
    const Layout l = layoutOf(variable);
    // Staggered axes need one more face value to average into each cell.
    std::array<std::int64_t, 3> count{};
    for (int a = 0; a < 3; ++a) count[a] = hi[a] - lo[a] + (l.staggered[a] ? 1 : 0);
    std::vector<size_t> start, extent;
    if (l.hasTime) start.push_back(static_cast<size_t>(time)), extent.push_back(1);
    for (int a = 2; a >= 0; --a) start.push_back(static_cast<size_t>(lo[a])), extent.push_back(static_cast<size_t>(count[a]));
    std::vector<float> raw(static_cast<std::size_t>(count[0] * count[1] * count[2]));
    const int rc = nc_get_vara_float(id_, l.id, start.data(), extent.data(), raw.data());
    if (rc != NC_NOERR) throw IoError(fmt::format("{}: cannot read {}: {}", path_, variable, nc_strerror(rc)));
    for (float& v : raw) {
      if (!(v >= l.validMin && v <= l.validMax) ||
          std::find(l.missing.begin(), l.missing.end(), v) != l.missing.end()) {
        v = std::numeric_limits<float>::quiet_NaN();
      } else if (l.packed) {
        v = static_cast<float>(v * l.scale + l.offset);
      }
    }

    // Average staggered faces to centres, one axis at a time.
    std::array<std::int64_t, 3> n = count;
    for (int a = 0; a < 3; ++a) {
      if (!l.staggered[a]) continue;
      std::array<std::int64_t, 3> m = n;
      m[a] -= 1;
      std::vector<float> centred(static_cast<std::size_t>(m[0] * m[1] * m[2]));
      std::array<std::int64_t, 3> step{1, n[0], n[0] * n[1]};
      for (std::int64_t k = 0; k < m[2]; ++k)
        for (std::int64_t j = 0; j < m[1]; ++j)
          for (std::int64_t i = 0; i < m[0]; ++i) {
            const std::int64_t at = i + n[0] * (j + n[1] * k);
            centred[static_cast<std::size_t>(i + m[0] * (j + m[1] * k))] =
                0.5f * (raw[static_cast<std::size_t>(at)] + raw[static_cast<std::size_t>(at + step[a])]);
          }
      raw = std::move(centred);
      n = m;
    }
    out = std::move(raw);
  }

 private:
  // A leading dimension named Time/time or the unlimited one counts as time.
  bool leadingTime(int var) const {
    int ndims = 0, dimids[NC_MAX_VAR_DIMS], unlimited = -1;
    nc_inq_varndims(id_, var, &ndims);
    if (ndims == 0) return false;
    nc_inq_vardimid(id_, var, dimids);
    nc_inq_unlimdim(id_, &unlimited);
    char name[NC_MAX_NAME + 1];
    nc_inq_dimname(id_, dimids[0], name);
    const std::string n = name;
    return dimids[0] == unlimited || n == "Time" || n == "time" || n == "t";
  }
  int spatialDims(int var) const {
    int ndims = 0;
    nc_inq_varndims(id_, var, &ndims);
    return ndims - (leadingTime(var) ? 1 : 0);
  }

  struct Layout {
    int id = -1;
    bool hasTime = false;
    int times = 1;
    std::array<std::int64_t, 3> centred{};
    std::array<bool, 3> staggered{};
    std::vector<float> missing;          // _FillValue (or the type's default fill) and missing_value
    float validMin = -std::numeric_limits<float>::infinity(), validMax = std::numeric_limits<float>::infinity();
    double scale = 1, offset = 0;        // CF packing: value = stored * scale_factor + add_offset
    bool packed = false;
  };

  std::string variableName(int var) const {
    if (var == NC_GLOBAL) return "the file";
    char name[NC_MAX_NAME + 1] = {};
    nc_inq_varname(id_, var, name);
    return fmt::format("variable '{}'", name);
  }

  // A numeric attribute's values (none when absent), refused by name when
  // it is text or holds other than 1..most values: they are read into
  // buffers of that size, so a file's count is never trusted.
  std::vector<double> numbers(int var, const char* name, std::size_t most) const {
    nc_type type = NC_NAT;
    size_t length = 0;
    if (nc_inq_att(id_, var, name, &type, &length) != NC_NOERR) return {};
    if (type == NC_CHAR || type == NC_STRING)
      throw InvalidArgument(fmt::format("{}: {}: attribute {} is text; expected a number", path_, variableName(var), name));
    if (length < 1 || length > most)
      throw InvalidArgument(fmt::format("{}: {}: attribute {} holds {} values; expected {}", path_, variableName(var),
                                        name, length, most == 1 ? "one" : fmt::format("1 to {}", most)));
    std::vector<double> values(length);
    if (nc_get_att_double(id_, var, name, values.data()) != NC_NOERR)
      throw InvalidArgument(fmt::format("{}: {}: attribute {} cannot be read as numbers", path_, variableName(var), name));
    return values;
  }

  // A text attribute (empty when absent or not text), however long.
  std::string text(int var, const char* name) const {
    nc_type type = NC_NAT;
    size_t length = 0;
    if (nc_inq_att(id_, var, name, &type, &length) != NC_NOERR || type != NC_CHAR) return {};
    std::string value(length, '\0');
    if (length > 0 && nc_get_att_text(id_, var, name, value.data()) != NC_NOERR) return {};
    return value.substr(0, value.find('\0'));
  }

  // The fill netCDF gives unwritten cells of a variable without _FillValue,
  // unless it was defined without fill; none for bytes (CF honours no
  // default there) and 64-bit integers (no float stands for theirs).
  std::optional<double> defaultFill(int var, nc_type type) const {
    const auto read = [&]<class T>(T) -> std::optional<double> {
      int noFill = 1;
      T value{};
      if (nc_inq_var_fill(id_, var, &noFill, &value) != NC_NOERR || noFill) return std::nullopt;
      return static_cast<double>(value);
    };
    switch (type) {
      case NC_SHORT: return read(short{});
      case NC_USHORT: return read(static_cast<unsigned short>(0));
      case NC_INT: return read(int{});
      case NC_UINT: return read(0u);
      case NC_FLOAT: return read(0.0f);
      case NC_DOUBLE: return read(0.0);
      default: return std::nullopt;
    }
  }

  // The values a variable's cells hold where nothing was written, and the
  // CF packing and valid range (compared with the stored values, as CF says).
  void readConventions(Layout& l, const std::string& variable) const {
    if (const std::vector<double> fill = numbers(l.id, "_FillValue", 1); !fill.empty()) {
      l.missing.push_back(static_cast<float>(fill[0]));
    } else {
      nc_type type = NC_NAT;
      nc_inq_vartype(id_, l.id, &type);
      if (const std::optional<double> unwritten = defaultFill(l.id, type))
        l.missing.push_back(static_cast<float>(*unwritten));
    }
    for (double m : numbers(l.id, "missing_value", 16)) l.missing.push_back(static_cast<float>(m));
    if (const std::vector<double> range = numbers(l.id, "valid_range", 2); !range.empty()) {
      if (range.size() != 2 || !(range[0] <= range[1]))
        throw InvalidArgument(fmt::format("{}: variable '{}': valid_range needs two values, the smaller first", path_, variable));
      l.validMin = static_cast<float>(range[0]), l.validMax = static_cast<float>(range[1]);
    }
    if (const std::vector<double> v = numbers(l.id, "valid_min", 1); !v.empty()) l.validMin = static_cast<float>(v[0]);
    if (const std::vector<double> v = numbers(l.id, "valid_max", 1); !v.empty()) l.validMax = static_cast<float>(v[0]);
    const std::vector<double> scale = numbers(l.id, "scale_factor", 1), offset = numbers(l.id, "add_offset", 1);
    if (!scale.empty()) l.scale = scale[0];
    if (!offset.empty()) l.offset = offset[0];
    if (!std::isfinite(l.scale) || !std::isfinite(l.offset))
      throw InvalidArgument(fmt::format("{}: variable '{}': scale_factor {:g} and add_offset {:g}; expected finite numbers",
                                        path_, variable, l.scale, l.offset));
    l.packed = !scale.empty() || !offset.empty();
  }

  Layout layoutOf(const std::string& variable) const {
    Layout l;
    if (nc_inq_varid(id_, variable.c_str(), &l.id) != NC_NOERR)
      throw InvalidArgument(fmt::format("{}: no variable '{}'; variables with 3 spatial dimensions: {}", path_, variable,
                                        fmt::join(variables(), ", ")));
    int ndims = 0;
    int dimids[NC_MAX_VAR_DIMS];
    nc_inq_varndims(id_, l.id, &ndims);
    nc_inq_vardimid(id_, l.id, dimids);
    l.hasTime = leadingTime(l.id);
    std::vector<std::string> names;
    std::vector<std::int64_t> lengths;
    for (int d = 0; d < ndims; ++d) {
      char name[NC_MAX_NAME + 1];
      size_t length = 0;
      nc_inq_dim(id_, dimids[d], name, &length);
      names.push_back(name);
      lengths.push_back(static_cast<std::int64_t>(length));
    }
    if (ndims - (l.hasTime ? 1 : 0) != 3)
      throw InvalidArgument(fmt::format("{}: variable '{}' has {} spatial dimensions ({}); expected 3 (z, y, x), "
                                        "optionally after a time dimension", path_, variable,
                                        ndims - (l.hasTime ? 1 : 0), fmt::join(names, ", ")));
    if (l.hasTime) {
      if (lengths[0] < 1 || lengths[0] > std::numeric_limits<int>::max())
        throw InvalidArgument(fmt::format("{}: variable '{}' has {} times along {}; expected 1 to {}", path_, variable,
                                          lengths[0], names[0], std::numeric_limits<int>::max()));
      l.times = static_cast<int>(lengths[0]);
    }
    const std::size_t first = l.hasTime ? 1 : 0;
    for (int a = 0; a < 3; ++a) {
      const std::int64_t n = lengths[first + 2 - static_cast<std::size_t>(a)];  // z, y, x order in the file
      const std::string& dim = names[first + 2 - static_cast<std::size_t>(a)];
      if (n < 1)
        throw InvalidArgument(fmt::format("{}: variable '{}' has no cells along {} ({} = 0)", path_, variable, "xyz"[a], dim));
      if (mass_[a] == 0) {
        l.centred[a] = n;
      } else if (n == mass_[a]) {
        l.centred[a] = n;
      } else if (n == mass_[a] + 1) {  // west_east_stag, nip1, ...
        l.centred[a] = mass_[a];
        l.staggered[a] = true;
      } else {
        throw InvalidArgument(fmt::format("{}: variable '{}' has {} = {} along axis {}; expected {} (cells) or {} "
                                          "(staggered)", path_, variable, dim, n, "xyz"[a], mass_[a], mass_[a] + 1));
      }
    }
    readConventions(l, variable);
    return l;
  }

  // Cell sizes from the conventions; notes say what was assumed.
  void spacing(GridDescription& g) const {
    if (conventions_ == "WRF") {
      const std::vector<double> dx = numbers(NC_GLOBAL, "DX", 1), dy = numbers(NC_GLOBAL, "DY", 1);
      if (dx.empty() || dy.empty()) {
        g.notes.push_back("no DX/DY global attributes: cells of 1 m");
        g.spacing = {1, 1, 1};
      } else {
        for (const auto& [name, v] : {std::pair{"DX", dx[0]}, std::pair{"DY", dy[0]}})
          if (!(std::isfinite(v) && v > 0))
            throw InvalidArgument(fmt::format("{}: global attribute {} is {:g}; expected a cell size in metres above 0",
                                              path_, name, v));
        g.spacing = {dx[0], dy[0], dx[0]};
      }
      wrfLevels(g);
    } else if (conventions_ == "CM1") {
      const char* centres[3] = {"xh", "yh", "zh"};
      const char* faces[3] = {"xf", "yf", "zf"};
      for (int a = 0; a < 3; ++a) {
        std::vector<double> c(static_cast<std::size_t>(mass_[a]));
        int v = -1;
        if (mass_[a] < 2 || nc_inq_varid(id_, centres[a], &v) != NC_NOERR) {
          g.notes.push_back(fmt::format("no {} coordinate: cells of 1 along {}", centres[a], "xyz"[a]));
          continue;
        }
        readCoordinate(v, centres[a], c);
        const double scale = unitsScale(v);
        for (double& x : c) x *= scale;
        checkRising(centres[a], c);
        g.spacing[static_cast<std::size_t>(a)] = (c.back() - c.front()) / static_cast<double>(c.size() - 1);
        double smallest = 1e300, largest = 0;
        for (std::size_t i = 1; i < c.size(); ++i) {
          smallest = std::min(smallest, c[i] - c[i - 1]);
          largest = std::max(largest, c[i] - c[i - 1]);
        }
        if (!(largest > smallest * 1.01)) continue;
        // Stretched: on its own faces (xf/yf/zf), or midway between the centres.
        std::vector<double> f(c.size() + 1);
        int fv = -1;
        const bool stored = nc_inq_varid(id_, faces[a], &fv) == NC_NOERR;
        if (stored) {
          readCoordinate(fv, faces[a], f);
          const double fscale = unitsScale(fv);
          for (double& x : f) x *= fscale;
          checkRising(faces[a], f);
        } else {
          for (std::size_t i = 1; i < c.size(); ++i) f[i] = 0.5 * (c[i - 1] + c[i]);
          f.front() = c.front() - (f[1] - c.front());
          f.back() = c.back() + (c.back() - f[c.size() - 1]);
        }
        g.faces[static_cast<std::size_t>(a)] = f;
        g.notes.push_back(fmt::format("{} is stretched ({:g} to {:g} m): rendered on its cells' faces ({})", centres[a],
                                      smallest, largest, stored ? faces[a] : fmt::format("midway between {}", centres[a])));
      }
    } else {
      g.notes.push_back("no grid conventions found: cells of 1 (set --spacing DX,DY,DZ)");
    }
  }

  // 1000 for coordinates in km, else 1 (m).
  double unitsScale(int var) const { return text(var, "units").rfind("km", 0) == 0 ? 1000.0 : 1.0; }

  // A 1-D coordinate of exactly out.size() values, or an error naming it.
  void readCoordinate(int var, const char* name, std::vector<double>& out) const {
    int ndims = 0, dim = -1;
    size_t length = 0;
    nc_inq_varndims(id_, var, &ndims);
    if (ndims == 1) nc_inq_vardimid(id_, var, &dim), nc_inq_dimlen(id_, dim, &length);
    if (ndims != 1 || length != out.size())
      throw InvalidArgument(fmt::format("{}: coordinate {} has {} dimension(s) of {} values; expected one of {}", path_,
                                        name, ndims, ndims == 1 ? length : 0, out.size()));
    if (const int rc = nc_get_var_double(id_, var, out.data()); rc != NC_NOERR)
      throw IoError(fmt::format("{}: cannot read coordinate {}: {}", path_, name, nc_strerror(rc)));
  }

  void checkRising(const char* name, const std::vector<double>& x) const {
    for (std::size_t i = 0; i < x.size(); ++i)
      if (!std::isfinite(x[i]) || (i > 0 && !(x[i] > x[i - 1])))
        throw InvalidArgument(fmt::format("{}: coordinate {} is {:g} at index {}{}; expected finite values rising "
                                          "from index to index",
                                          path_, name, x[i], i, i > 0 ? fmt::format(" after {:g}", x[i - 1]) : ""));
  }

  // (Time, bottom_top_stag, south_north, west_east), as WRF writes PH and PHB.
  bool onWLevels(int var) const {
    int ndims = 0, dims[NC_MAX_VAR_DIMS];
    nc_inq_varndims(id_, var, &ndims);
    if (ndims != 4) return false;
    nc_inq_vardimid(id_, var, dims);
    const std::int64_t expected[4] = {0, mass_[2] + 1, mass_[1], mass_[0]};
    for (int d = 1; d < 4; ++d) {
      size_t n = 0;
      nc_inq_dimlen(id_, dims[d], &n);
      if (static_cast<std::int64_t>(n) != expected[d]) return false;
    }
    return true;
  }

  // WRF's vertical levels: heights of the w levels from the geopotential
  // (PH + PHB) / g of the first time. Used as a stretched z when every column
  // has the same levels (no terrain-following variation); otherwise the
  // cells are uniform, as Srend drew them.
  void wrfLevels(GridDescription& g) const {
    int ph = -1, phb = -1;
    const std::int64_t nx = mass_[0], ny = mass_[1], nz = mass_[2];
    if (nc_inq_varid(id_, "PH", &ph) != NC_NOERR || nc_inq_varid(id_, "PHB", &phb) != NC_NOERR) {
      g.notes.push_back(fmt::format("no PH/PHB: vertical levels rendered as uniform cells of DX = {:g} m", g.spacing[2]));
      return;
    }
    if (!onWLevels(ph) || !onWLevels(phb)) {
      g.notes.push_back("PH/PHB not on the w levels: vertical levels rendered as uniform cells");
      return;
    }
    // Bands of rows of one level at a time (at most ~2^20 values each, so
    // memory stays bounded whatever the grid): each level's mean height and
    // how far its columns stray from it.
    constexpr double kGravity = 9.81;
    const std::int64_t rows = std::clamp<std::int64_t>((std::int64_t{1} << 20) / std::max<std::int64_t>(nx, 1), 1, ny);
    std::vector<float> pa(static_cast<std::size_t>(nx * rows)), pb(pa.size());
    std::vector<double> mean(static_cast<std::size_t>(nz + 1), 0.0);
    double spread = 0, thinnest = 1e300;
    for (std::int64_t k = 0; k <= nz; ++k) {
      double sum = 0, low = 1e300, high = -1e300;
      for (std::int64_t j = 0; j < ny; j += rows) {
        const std::int64_t band = std::min(rows, ny - j);
        const size_t start[4] = {0, static_cast<size_t>(k), static_cast<size_t>(j), 0};
        const size_t count[4] = {1, 1, static_cast<size_t>(band), static_cast<size_t>(nx)};
        if (nc_get_vara_float(id_, ph, start, count, pa.data()) != NC_NOERR ||
            nc_get_vara_float(id_, phb, start, count, pb.data()) != NC_NOERR) {
          g.notes.push_back("PH/PHB cannot be read: vertical levels rendered as uniform cells");
          return;
        }
        for (std::size_t i = 0; i < static_cast<std::size_t>(band * nx); ++i) {
          const double z = (pa[i] + pb[i]) / kGravity;
          sum += z, low = std::min(low, z), high = std::max(high, z);
        }
      }
      const double m = sum / static_cast<double>(nx * ny);
      mean[static_cast<std::size_t>(k)] = m;
      spread = std::max({spread, high - m, m - low});
      if (k > 0) thinnest = std::min(thinnest, m - mean[static_cast<std::size_t>(k - 1)]);
    }
    if (!(thinnest > 0) || spread > 0.01 * thinnest) {
      g.notes.push_back(fmt::format("WRF levels differ between columns by up to {:.0f} m (terrain): rendered as uniform "
                                    "cells of DX = {:g} m",
                                    spread, g.spacing[2]));
      return;
    }
    const double base = mean.front();
    for (double& z : mean) z -= base;  // heights above the lowest level
    g.spacing[2] = mean.back() / static_cast<double>(nz);
    g.faces[2] = mean;
    g.notes.push_back(fmt::format("WRF levels (PH + PHB) are the same in every column: rendered on them ({:g} to {:g} m "
                                  "thick)",
                                  thinnest, [&] {
                                    double thickest = 0;
                                    for (std::int64_t k = 1; k <= nz; ++k)
                                      thickest = std::max(thickest, mean[static_cast<std::size_t>(k)] - mean[static_cast<std::size_t>(k - 1)]);
                                    return thickest;
                                  }()));
  }

  int id_ = -1;
  std::string conventions_;
  std::map<std::string, std::int64_t> dims_;
  std::array<std::int64_t, 3> mass_{};
};

}  // namespace

std::unique_ptr<SolverFile> openNetcdf(const std::string& path) { return std::make_unique<NetcdfFile>(path); }

}  // namespace kiln::formats::detail
