// SPDX-License-Identifier: Apache-2.0
#include "kiln/scenes/decomposition.h"

#include <charconv>

#include <fmt/format.h>

#include "kiln/core/error.h"

namespace kiln::scenes {

std::vector<std::int64_t> evenCuts(std::int64_t cells, int parts) {
  if (parts < 1 || parts > cells)
    throw InvalidArgument(fmt::format("bricks: {} parts of {} cells; expected 1 <= parts <= cells", parts, cells));
  std::vector<std::int64_t> cuts;
  for (int i = 0; i <= parts; ++i) cuts.push_back(i * cells / parts);
  return cuts;
}

std::vector<BrickExtent> decompose(const AxisCuts& cuts) {
  for (int a = 0; a < 3; ++a) {
    const auto& c = cuts[a];
    if (c.size() < 2 || c.front() != 0)
      throw InvalidArgument(fmt::format("bricks: axis {} cuts must start at 0 and have at least one brick", a));
    for (std::size_t i = 1; i < c.size(); ++i)
      if (c[i] <= c[i - 1])
        throw InvalidArgument(fmt::format("bricks: axis {} cut {} is {} after {}; expected ascending cuts", a, i,
                                          c[i], c[i - 1]));
  }
  std::vector<BrickExtent> bricks;
  for (std::size_t k = 0; k + 1 < cuts[2].size(); ++k)
    for (std::size_t j = 0; j + 1 < cuts[1].size(); ++j)
      for (std::size_t i = 0; i + 1 < cuts[0].size(); ++i) {
        const std::size_t at[3] = {i, j, k};
        BrickExtent b;
        for (int a = 0; a < 3; ++a) {
          b.origin[a] = cuts[a][at[a]];
          b.size[a] = static_cast<int>(cuts[a][at[a] + 1] - cuts[a][at[a]]);
        }
        bricks.push_back(b);
      }
  return bricks;
}

std::array<int, 3> parseBrickCounts(const std::string& text) {
  std::array<int, 3> counts{};
  const char* p = text.data();
  const char* end = text.data() + text.size();
  for (int a = 0; a < 3; ++a) {
    auto [next, ec] = std::from_chars(p, end, counts[a]);
    const bool separatorOk = a == 2 ? next == end : (next != end && (*next == 'x' || *next == 'X'));
    if (ec != std::errc() || !separatorOk || counts[a] < 1)
      throw InvalidArgument(fmt::format("--bricks '{}': expected NXxNYxNZ with positive counts, e.g. 2x3x2", text));
    p = next + (a == 2 ? 0 : 1);
  }
  return counts;
}

}  // namespace kiln::scenes
