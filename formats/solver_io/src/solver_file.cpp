// SPDX-License-Identifier: Apache-2.0
// What every solver-file reader shares: expressions over variables, and the
// brick read with ghost cells clamped to the grid.
#include "kiln/formats/solver_file.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "kiln/core/error.h"
#include "solver_file_detail.h"

namespace kiln::formats {

namespace detail {

Expression parseExpression(const std::string& text) {
  Expression e;
  std::string s;
  for (char c : text)
    if (c != ' ') s += c;
  if (s == "wind") s = "speed(U,V,W)";
  const auto splitOn = [](const std::string& body, char sep) {
    std::vector<std::string> parts;
    std::size_t start = 0;
    for (;;) {
      const std::size_t at = body.find(sep, start);
      parts.push_back(body.substr(start, at - start));
      if (at == std::string::npos) break;
      start = at + 1;
    }
    return parts;
  };
  if (s.rfind("speed(", 0) == 0 && s.back() == ')') {
    e.kind = Expression::Speed;
    e.variables = splitOn(s.substr(6, s.size() - 7), ',');
    if (e.variables.size() < 2 || e.variables.size() > 3)
      throw InvalidArgument(fmt::format("--var '{}': speed() takes 2 or 3 components, e.g. speed(U,V,W)", text));
  } else {
    e.kind = Expression::Sum;
    e.variables = splitOn(s, '+');
  }
  for (const std::string& v : e.variables)
    if (v.empty()) throw InvalidArgument(fmt::format("--var '{}': empty variable name; expected NAME, A+B+C or speed(U,V,W)", text));
  return e;
}

}  // namespace detail

// Every brick reads through this, and describing may read whole coordinate
// and level variables: once per expression, not once per brick.
GridDescription SolverFile::describedOnce(const std::string& expression) const {
  const std::lock_guard lock(describedMutex_);
  auto found = described_.find(expression);
  if (found == described_.end()) found = described_.emplace(expression, describe(expression)).first;
  return found->second;
}

void SolverFile::read(const std::string& expression, int time, std::array<std::int64_t, 3> origin,
                      std::array<int, 3> size, int ghost, std::vector<float>& out) const {
  const detail::Expression e = detail::parseExpression(expression);
  const GridDescription grid = describedOnce(expression);
  for (int a = 0; a < 3; ++a)
    if (grid.cells[a] < 1 || size[a] < 1 || ghost < 0)
      throw InvalidArgument(fmt::format("{}: '{}': a brick of {} cells with {} ghosts along {} of a grid of {}; expected "
                                        "at least one cell in both and no negative ghosts",
                                        path_, expression, size[a], ghost, "xyz"[a], grid.cells[a]));
  if (time < 0 || time >= grid.times)
    throw InvalidArgument(fmt::format("{}: time index {} is out of range; the file has {} times (0..{})", path_, time,
                                      grid.times, grid.times - 1));
  std::array<std::int64_t, 3> lo{}, hi{}, full{};
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::clamp<std::int64_t>(origin[a] - ghost, 0, grid.cells[a] - 1);
    hi[a] = std::clamp<std::int64_t>(origin[a] + size[a] + ghost, lo[a] + 1, grid.cells[a]);
    full[a] = size[a] + 2 * ghost;
  }
  const std::size_t count = static_cast<std::size_t>(full[0] * full[1] * full[2]);
  out.assign(count, 0.0f);
  std::vector<float> part;
  const std::int64_t px = hi[0] - lo[0], py = hi[1] - lo[1];
  for (std::size_t v = 0; v < e.variables.size(); ++v) {
    readCentred(e.variables[v], time, lo, hi, part);
    for (std::int64_t k = 0; k < full[2]; ++k) {
      const std::int64_t kk = std::clamp<std::int64_t>(origin[2] - ghost + k, lo[2], hi[2] - 1) - lo[2];
      for (std::int64_t j = 0; j < full[1]; ++j) {
        const std::int64_t jj = std::clamp<std::int64_t>(origin[1] - ghost + j, lo[1], hi[1] - 1) - lo[1];
        for (std::int64_t i = 0; i < full[0]; ++i) {
          const std::int64_t ii = std::clamp<std::int64_t>(origin[0] - ghost + i, lo[0], hi[0] - 1) - lo[0];
          const float value = part[static_cast<std::size_t>(ii + px * (jj + py * kk))];
          float& o = out[static_cast<std::size_t>(i + full[0] * (j + full[1] * k))];
          o = e.kind == detail::Expression::Sum ? o + value : o + value * value;  // NaN propagates
        }
      }
    }
  }
  if (e.kind == detail::Expression::Speed)
    for (float& o : out) o = std::sqrt(o);
}

}  // namespace kiln::formats
