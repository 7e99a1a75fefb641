// SPDX-License-Identifier: Apache-2.0
#include "kiln/core/fault_injection.h"

#include <cstdlib>
#include <string>
#include <utility>
#include <vector>

namespace kiln {

bool faultRequested(std::string_view site, int rank) {
  static const std::vector<std::pair<std::string, std::string>> faults = [] {
    std::vector<std::pair<std::string, std::string>> list;
    const char* text = std::getenv("KILN_FAULT");
    std::string_view rest = text ? text : "";
    while (!rest.empty()) {
      const std::size_t comma = rest.find(',');
      const std::string_view item = rest.substr(0, comma);
      const std::size_t at = item.find('@');
      if (at != std::string_view::npos) list.emplace_back(item.substr(0, at), item.substr(at + 1));
      rest = comma == std::string_view::npos ? std::string_view() : rest.substr(comma + 1);
    }
    return list;
  }();
  for (const auto& [name, who] : faults)
    if (name == site && (who == "*" || who == std::to_string(rank))) return true;
  return false;
}

}  // namespace kiln
