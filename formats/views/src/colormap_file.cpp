// SPDX-License-Identifier: Apache-2.0
#include "kiln/formats/colormap_file.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>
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

// The columns a file may declare in a comment line of its own ("# r g b a"),
// which settles 256 lines of four numbers: a colour table with opacity, or
// colours at positions.
enum class Columns { Unknown, Positioned, Table };

Columns declaredColumns(std::string_view comment) {
  std::istringstream words{std::string(comment)};
  std::string joined;
  for (std::string w; words >> w;) joined += (joined.empty() ? "" : " ") + w;
  if (joined == "f r g b" || joined == "f r g b a") return Columns::Positioned;
  if (joined == "r g b" || joined == "r g b a") return Columns::Table;
  return Columns::Unknown;
}

// Every field of a line as a number, or an error naming the line and the field.
Row parseLine(const fs::path& path, int number, std::string line, Columns& declared) {
  if (const auto hash = line.find('#'); hash != std::string::npos) {
    const Columns said = declaredColumns(std::string_view(line).substr(hash + 1));
    if (line.find_first_not_of(" \t") == hash && said != Columns::Unknown) declared = said;
    line.erase(hash);
  }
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

// 256 rows of r g b [a] are a colour table; otherwise rows are f r g b [a].
// Four numbers a row fit both: when the first column rises from 0 to 1, as
// positions do, the file must say which it holds.
bool isColourTable(const fs::path& path, const std::vector<Row>& rows, Columns declared) {
  if (declared != Columns::Unknown) return declared == Columns::Table;
  if (rows.size() != 256) return false;
  if (!std::all_of(rows.begin(), rows.end(), [](const Row& r) { return r.values.size() <= 4; })) return false;
  const bool allFour = std::all_of(rows.begin(), rows.end(), [](const Row& r) { return r.values.size() == 4; });
  const bool rising = std::is_sorted(rows.begin(), rows.end(), [](const Row& a, const Row& b) {
    return a.values[0] < b.values[0];
  });
  if (allFour && rising && rows.front().values[0] == 0 && rows.back().values[0] == 1)
    throw InvalidArgument(fmt::format("{}: 256 lines of four numbers whose first rises from 0 to 1 read as 'r g b a' "
                                      "or as 'f r g b'; expected a comment line '# r g b a' or '# f r g b' saying which",
                                      path.string()));
  return true;
}

}  // namespace

render::TransferFunction readColormapFile(const fs::path& path, double opacity) {
  std::ifstream in(path);
  if (!in) throw IoError(fmt::format("{}: cannot open colormap file", path.string()));
  std::vector<Row> rows;
  std::string line;
  Columns declared = Columns::Unknown;
  for (int number = 1; std::getline(in, line); ++number)
    if (Row row = parseLine(path, number, line, declared); !row.values.empty()) rows.push_back(std::move(row));
  const bool table = isColourTable(path, rows, declared);
  std::vector<render::TransferFunction::ColorPoint> color;
  std::vector<render::TransferFunction::OpacityPoint> alpha;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const std::vector<float>& r = rows[i].values;
    const std::string where = fmt::format("{}:{}", path.string(), rows[i].line);
    const float f = !table ? r[0] : rows.size() > 1 ? static_cast<float>(i) / static_cast<float>(rows.size() - 1) : 0.0f;
    const std::size_t c = table ? 0 : 1;
    if (r.size() < c + 3 || r.size() > c + 4)
      throw InvalidArgument(fmt::format("{}: {} numbers; expected {}", where, r.size(),
                                        table ? "'r g b [a]' (a colour table)" : "'f r g b [a]' (or 256 lines of 'r g b [a]')"));
    // Colours and opacities are fractions; the positions f too (of the value range).
    for (std::size_t k = 0; k < r.size(); ++k)
      if (!(r[k] >= 0 && r[k] <= 1))
        throw InvalidArgument(fmt::format("{}: {} {} is outside [0, 1]", where,
                                          !table && k == 0 ? "position f" : k - c == 3 ? "opacity" : "colour", r[k]));
    color.push_back({f, r[c], r[c + 1], r[c + 2]});
    if (r.size() == c + 4) alpha.push_back({f, r[c + 3]});
  }
  if (color.empty()) throw InvalidArgument(fmt::format("{}: no colours", path.string()));
  // An opacity on some lines only would leave the others' unsaid, not ramped.
  const std::size_t c = table ? 0 : 1;
  for (const Row& r : rows)
    if ((r.values.size() == c + 4) != (rows.front().values.size() == c + 4))
      throw InvalidArgument(fmt::format("{}:{}: {} but line {} {}; expected every line with one, or none "
                                        "(then opacities ramp from 0 to --opacity)",
                                        path.string(), r.line, r.values.size() == c + 4 ? "has an opacity" : "has no opacity",
                                        rows.front().line, rows.front().values.size() == c + 4 ? "has one" : "has none"));
  if (alpha.empty()) alpha = {{0, 0}, {1, static_cast<float>(opacity)}};
  try {
    return render::TransferFunction(std::move(color), std::move(alpha));
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(fmt::format("{}: {}", path.string(), e.what()));
  }
}

}  // namespace kiln::formats
