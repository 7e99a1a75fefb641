// SPDX-License-Identifier: Apache-2.0
#include "kiln/formats/colormap_file.h"

#include <algorithm>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "kiln/core/error.h"

namespace kiln::formats {
namespace fs = std::filesystem;

render::TransferFunction readColormapFile(const fs::path& path, double opacity) {
  std::ifstream in(path);
  if (!in) throw IoError(fmt::format("{}: cannot open colormap file", path.string()));
  std::vector<std::vector<float>> rows;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    std::istringstream fields(line);
    std::vector<float> row;
    float v;
    while (fields >> v) row.push_back(v);
    if (row.empty()) continue;
    if (row.size() < 3 || row.size() > 5)
      throw InvalidArgument(fmt::format("{}:{}: {} numbers; expected 'f r g b [a]' or 'r g b [a]'", path.string(), number,
                                        row.size()));
    rows.push_back(row);
  }
  // 256 rows of r g b [a] are a color table; otherwise rows are f r g b [a].
  const bool table = rows.size() == 256 && std::all_of(rows.begin(), rows.end(), [](auto& r) { return r.size() <= 4; });
  std::vector<render::TransferFunction::ColorPoint> color;
  std::vector<render::TransferFunction::OpacityPoint> alpha;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    const float f = table ? static_cast<float>(i) / 255.0f : r[0];
    const std::size_t c = table ? 0 : 1;
    if (r.size() < c + 3) throw InvalidArgument(fmt::format("{}: row {} lacks r g b", path.string(), i + 1));
    color.push_back({f, r[c], r[c + 1], r[c + 2]});
    if (r.size() == c + 4) alpha.push_back({f, r[c + 3]});
  }
  if (color.empty()) throw InvalidArgument(fmt::format("{}: no colours", path.string()));
  if (alpha.empty()) alpha = {{0, 0}, {1, static_cast<float>(opacity)}};
  return render::TransferFunction(std::move(color), std::move(alpha));
}

}  // namespace kiln::formats
