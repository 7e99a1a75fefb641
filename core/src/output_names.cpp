// SPDX-License-Identifier: Apache-2.0
#include "kiln/core/output_names.h"

#include <algorithm>
#include <charconv>

#include <fmt/format.h>

namespace kiln {
namespace {

constexpr std::string_view kView = "{view}", kDump = "{dump}", kLayer = "{layer}";

std::string effectivePattern(std::string pattern, bool layered) {
  if (pattern.empty()) pattern = layered ? "{view}.layer{layer}.{dump}" : "{view}.{dump}";
  // Layers must not collide when a pattern forgets them.
  if (layered && pattern.find(kLayer) == std::string::npos) pattern += ".layer{layer}";
  return pattern;
}

std::string escapeRegex(std::string_view text) {
  std::string out;
  for (char c : text) {
    if (std::string_view("\\^$.|?*+()[]{}").find(c) != std::string_view::npos) out += '\\';
    out += c;
  }
  return out;
}

}  // namespace

OutputNamePattern::OutputNamePattern(std::string pattern, bool layered)
    : pattern_(effectivePattern(std::move(pattern), layered)), layered_(layered) {
  std::string re = "^";
  int group = 0;
  for (std::size_t i = 0; i < pattern_.size();) {
    if (pattern_.compare(i, kView.size(), kView) == 0) {
      re += viewGroup_ ? "(?:[^/]+)" : "([^/]+)";
      if (!viewGroup_) viewGroup_ = ++group;
      i += kView.size();
    } else if (pattern_.compare(i, kDump.size(), kDump) == 0) {
      re += dumpGroup_ ? "(?:[0-9]{6,})" : "([0-9]{6,})";
      if (!dumpGroup_) dumpGroup_ = ++group;
      i += kDump.size();
    } else if (pattern_.compare(i, kLayer.size(), kLayer) == 0) {
      re += layerGroup_ ? "(?:[0-9]{2,})" : "([0-9]{2,})";
      if (!layerGroup_) layerGroup_ = ++group;
      i += kLayer.size();
    } else {
      re += escapeRegex(std::string_view(pattern_).substr(i, 1));
      ++i;
    }
  }
  matcher_ = std::regex(re + "$");
}

OutputNamePattern OutputNamePattern::of(const View& view) {
  return OutputNamePattern(view.outputPattern, layerCount(view) > 1);
}

std::string OutputNamePattern::stem(std::string_view viewName, std::string_view dump,
                                    std::optional<std::uint32_t> layer) const {
  const std::string layerText = layer ? fmt::format("{:02}", *layer) : std::string("00");
  std::string out;
  for (std::size_t i = 0; i < pattern_.size();) {
    if (pattern_.compare(i, kView.size(), kView) == 0) out += viewName, i += kView.size();
    else if (pattern_.compare(i, kDump.size(), kDump) == 0) out += dump, i += kDump.size();
    else if (pattern_.compare(i, kLayer.size(), kLayer) == 0) out += layerText, i += kLayer.size();
    else out += pattern_[i++];
  }
  return out;
}

std::optional<OutputNamePattern::Parsed> OutputNamePattern::parse(std::string_view stem) const {
  std::match_results<std::string_view::const_iterator> m;
  if (!std::regex_match(stem.begin(), stem.end(), m, matcher_) || !dumpGroup_) return std::nullopt;
  Parsed p;
  if (viewGroup_) p.view = m[viewGroup_].str();
  // Digits that do not fit (past 2^64 - 1, or 2^32 - 1 for a layer) name no output of kiln's.
  const auto number = [](const auto& group, auto& out) {
    const auto [end, error] = std::from_chars(&*group.first, &*group.first + group.length(), out);
    return error == std::errc() && end == &*group.first + group.length();
  };
  if (m[dumpGroup_].length() == 0 || !number(m[dumpGroup_], p.dump)) return std::nullopt;
  if (layered_ && layerGroup_) {
    std::uint32_t layer = 0;
    if (m[layerGroup_].length() == 0 || !number(m[layerGroup_], layer)) return std::nullopt;
    p.layer = layer;
  }
  return p;
}

std::string outputStem(const View& view, std::string_view dump, std::optional<std::uint32_t> layer) {
  return OutputNamePattern(view.outputPattern, layer.has_value()).stem(view.name, dump, layer);
}

std::string outputStem(const View& view, std::uint64_t dump, std::optional<std::uint32_t> layer) {
  return outputStem(view, fmt::format("{:06}", dump), layer);
}

std::string outputPatternProblem(std::string_view p, std::uint32_t layers) {
  if (p.empty()) return {};
  const auto problem = [&](std::string_view what) { return fmt::format("output pattern '{}': {}", p, what); };
  if (p.front() == '/' || p.back() == '/' || p.find("//") != std::string_view::npos)
    return problem("expected a relative path such as '{view}/{dump}'");
  for (std::size_t at = 0; (at = p.find('{', at)) != std::string_view::npos; ++at) {
    const std::string_view rest = p.substr(at);
    if (!rest.starts_with(kView) && !rest.starts_with(kDump) && !rest.starts_with(kLayer))
      return problem(fmt::format("unknown placeholder at {}; expected {{view}}, {{dump}} or {{layer}}", rest));
  }
  if (p.find('}') != std::string_view::npos && p.find('{') == std::string_view::npos) return problem("stray '}'");
  for (std::size_t start = 0; start <= p.size();) {
    const std::size_t end = std::min(p.find('/', start), p.size());
    const std::string_view part = p.substr(start, end - start);
    if (part == "." || part == "..") return problem("'.' and '..' are not allowed");
    start = end + 1;
  }
  if (p.find(kDump) == std::string_view::npos) return problem("expected {dump}, so steps do not overwrite each other");
  if (layers > 1 && p.find(kLayer) == std::string_view::npos)
    return problem(fmt::format("the view has {} shell layers; expected {{layer}}", layers));
  return {};
}

std::string fileStemProblem(std::string_view name) {
  if (name.empty()) return "is empty; expected a name for the output files";
  if (name.find('/') != std::string_view::npos) return fmt::format("'{}' contains '/'; expected a plain file-name stem", name);
  if (name.front() == '.') return fmt::format("'{}' starts with '.'; expected a plain file-name stem", name);
  if (std::any_of(name.begin(), name.end(), [](char c) { return static_cast<unsigned char>(c) < 0x20 || c == 0x7f; }))
    return "holds a control character; expected a plain file-name stem";
  return {};
}

}  // namespace kiln
