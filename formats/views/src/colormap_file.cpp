// SPDX-License-Identifier: Apache-2.0
#include "kiln/formats/colormap_file.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "kiln/core/error.h"

namespace kiln::formats {
namespace fs = std::filesystem;

namespace {

struct Row {
  int line = 0;
  std::vector<float> values;
};

// Every field of a line as a number, or an error naming the line and the field.
Row parseLine(const fs::path& path, int number, std::string line) {
  if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
  std::istringstream fields(line);
  Row row{number, {}};
  for (std::string field; fields >> field;) {
    char* end = nullptr;
    const float v = std::strtof(field.c_str(), &end);
    if (end == field.c_str() || *end != '\0' || !std::isfinite(v))
      throw InvalidArgument(fmt::format("{}:{}: '{}' is not a number; expected 'f r g b [a]' or 'r g b [a]'",
                                        path.string(), number, field));
    row.values.push_back(v);
  }
  if (!row.values.empty() && (row.values.size() < 3 || row.values.size() > 5))
    throw InvalidArgument(fmt::format("{}:{}: {} numbers; expected 'f r g b [a]' or 'r g b [a]'", path.string(), number,
                                      row.values.size()));
  return row;
}

}  // namespace

render::TransferFunction readColormapFile(const fs::path& path, double opacity) {
  std::ifstream in(path);
  if (!in) throw IoError(fmt::format("{}: cannot open colormap file", path.string()));
  std::vector<Row> rows;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number)
    if (Row row = parseLine(path, number, line); !row.values.empty()) rows.push_back(std::move(row));
  // 256 rows of r g b [a] are a color table; otherwise rows are f r g b [a].
  const bool table =
      rows.size() == 256 && std::all_of(rows.begin(), rows.end(), [](const Row& r) { return r.values.size() <= 4; });
  std::vector<render::TransferFunction::ColorPoint> color;
  std::vector<render::TransferFunction::OpacityPoint> alpha;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const std::vector<float>& r = rows[i].values;
    const std::string where = fmt::format("{}:{}", path.string(), rows[i].line);
    const float f = table ? static_cast<float>(i) / 255.0f : r[0];
    const std::size_t c = table ? 0 : 1;
    if (r.size() < c + 3)
      throw InvalidArgument(fmt::format("{}: {} numbers; expected 'f r g b [a]' (or 256 lines of 'r g b [a]')", where,
                                        r.size()));
    // Colours and opacities are fractions; the positions f too (of the value range).
    for (std::size_t k = 0; k < r.size(); ++k)
      if (!(r[k] >= 0 && r[k] <= 1))
        throw InvalidArgument(fmt::format("{}: {} {} is outside [0, 1]", where,
                                          !table && k == 0 ? "position f" : k - c == 3 ? "opacity" : "colour", r[k]));
    color.push_back({f, r[c], r[c + 1], r[c + 2]});
    if (r.size() == c + 4) alpha.push_back({f, r[c + 3]});
  }
  if (color.empty()) throw InvalidArgument(fmt::format("{}: no colours", path.string()));
  if (alpha.empty()) alpha = {{0, 0}, {1, static_cast<float>(opacity)}};
  try {
    return render::TransferFunction(std::move(color), std::move(alpha));
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(fmt::format("{}: {}", path.string(), e.what()));
  }
}

}  // namespace kiln::formats
