// SPDX-License-Identifier: Apache-2.0
// Numbers read from text a person typed (a flag, an environment variable):
// the whole text or nothing. sscanf and strtol stop at the first character
// they do not want and wrap values that do not fit, so "1x" read as 1 and
// 4294967297 as 1; these refuse both, and the caller names what it read.
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <string_view>
#include <vector>

namespace kiln {

// A base-10 integer (digits with an optional '-') that is all of `text`
// and lies in [low, high].
std::optional<std::int64_t> wholeInteger(std::string_view text,
                                         std::int64_t low = std::numeric_limits<std::int64_t>::min(),
                                         std::int64_t high = std::numeric_limits<std::int64_t>::max());

// The same as an int, at least `low`.
inline std::optional<int> wholeInt(std::string_view text, int low = std::numeric_limits<int>::min()) {
  const std::optional<std::int64_t> value = wholeInteger(text, low, std::numeric_limits<int>::max());
  return value ? std::optional<int>(static_cast<int>(*value)) : std::nullopt;
}

// A finite decimal number that is all of `text` ("inf" and "nan" refused).
std::optional<double> wholeFiniteNumber(std::string_view text);

// `text` cut at every `separator`, empty fields kept (so "1,,2" has three):
// a caller wanting N fields checks the count instead of ignoring extras.
std::vector<std::string_view> splitFields(std::string_view text, char separator);

}  // namespace kiln
