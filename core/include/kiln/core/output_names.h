// SPDX-License-Identifier: Apache-2.0
// Finished-image names: built from a view's output pattern when finish
// writes them, and read back by the same rules when a movie or a gallery
// looks for them. Patterns hold `{view}`, `{dump}` (at least 6 digits) and
// `{layer}` (at least 2 digits) and may name subfolders; the default is
// "{view}.{dump}", or "{view}.layer{layer}.{dump}" for layered views.
#pragma once

#include <cstdint>
#include <optional>
#include <regex>
#include <string>
#include <string_view>

#include "kiln/core/view.h"

namespace kiln {

class OutputNamePattern {
 public:
  // An empty pattern means the default for `layered`.
  OutputNamePattern(std::string pattern, bool layered);
  static OutputNamePattern of(const View& view);

  const std::string& text() const { return pattern_; }
  bool layered() const { return layered_; }

  // The stem (relative path, no extension). `dump` is a number's 6-digit
  // form or a word such as "latest".
  std::string stem(std::string_view viewName, std::string_view dump, std::optional<std::uint32_t> layer) const;

  // Reads a stem back; nullopt when it is not a name this pattern makes
  // (including "latest" names). `view` is empty when the pattern has no {view}.
  struct Parsed {
    std::string view;
    std::uint64_t dump = 0;
    std::optional<std::uint32_t> layer;
  };
  std::optional<Parsed> parse(std::string_view stem) const;

 private:
  std::string pattern_;
  bool layered_;
  std::regex matcher_;
  int viewGroup_ = 0, dumpGroup_ = 0, layerGroup_ = 0;
};

// The finished image's stem for a view, dump and (layered views) layer.
std::string outputStem(const View& view, std::string_view dump, std::optional<std::uint32_t> layer = std::nullopt);
std::string outputStem(const View& view, std::uint64_t dump, std::optional<std::uint32_t> layer = std::nullopt);

// What is wrong with a pattern for a view of `layers` layers; empty when fine.
std::string outputPatternProblem(std::string_view pattern, std::uint32_t layers);

// What is wrong with `name` as the start of output file names (a view's
// name, an exploration's variable), or "": empty, a '/', a leading '.' (".."
// would climb out of the output folder in a pattern such as {view}/{dump},
// and a dot file is taken for a temporary) or a control character.
std::string fileStemProblem(std::string_view name);

}  // namespace kiln
