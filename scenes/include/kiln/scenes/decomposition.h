// SPDX-License-Identifier: Apache-2.0
// How a global grid is split into bricks, as solver ranks would own them.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace kiln::scenes {

struct BrickExtent {
  std::array<std::int64_t, 3> origin{0, 0, 0};  // first owned cell
  std::array<int, 3> size{0, 0, 0};             // owned cells per axis
};

// Cut positions per axis: cuts[a] = {0, c1, ..., N}, strictly ascending.
using AxisCuts = std::array<std::vector<std::int64_t>, 3>;

// Splits N cells into `parts` nearly equal pieces (uneven when N % parts != 0).
std::vector<std::int64_t> evenCuts(std::int64_t cells, int parts);

// Bricks of the product of the cuts, x fastest (brick id = index in the result).
// Throws InvalidArgument when the cuts are not ascending from 0 to a common end.
std::vector<BrickExtent> decompose(const AxisCuts& cuts);

// Parses "NXxNYxNZ" (e.g. "2x3x2"). Throws InvalidArgument naming the text.
std::array<int, 3> parseBrickCounts(const std::string& text);

}  // namespace kiln::scenes
