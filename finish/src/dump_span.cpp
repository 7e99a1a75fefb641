// SPDX-License-Identifier: Apache-2.0
#include <algorithm>
#include <charconv>

#include <fmt/format.h>

#include "kiln/core/error.h"
#include "kiln/finish/finish_options.h"

namespace kiln::finish {

bool DumpSpan::contains(std::uint64_t dump) const {
  if ((first && dump < *first) || (last && dump > *last)) return false;
  return step <= 1 || (dump - first.value_or(0)) % step == 0;
}

DumpSpan parseDumpSpan(std::string_view text) {
  const auto bad = [&](std::string_view why) {
    return InvalidArgument(fmt::format("dump span '{}': {}; expected A:B[:STEP], A:, :B or A", text, why));
  };
  const auto number = [&](std::string_view part) -> std::optional<std::uint64_t> {
    if (part.empty()) return std::nullopt;
    std::uint64_t value = 0;
    const auto [end, ec] = std::from_chars(part.data(), part.data() + part.size(), value);
    if (ec != std::errc() || end != part.data() + part.size()) throw bad(fmt::format("'{}' is not a dump number", part));
    return value;
  };
  DumpSpan span;
  std::vector<std::string_view> parts;
  for (std::size_t start = 0;;) {
    const std::size_t colon = text.find(':', start);
    parts.push_back(text.substr(start, colon == std::string_view::npos ? std::string_view::npos : colon - start));
    if (colon == std::string_view::npos) break;
    start = colon + 1;
  }
  if (parts.size() > 3) throw bad("too many ':'");
  span.first = number(parts[0]);
  span.last = parts.size() == 1 ? span.first : number(parts[1]);
  if (parts.size() == 3) {
    const std::optional<std::uint64_t> step = number(parts[2]);
    if (!step || *step == 0) throw bad("the step must be a positive number");
    span.step = *step;
  }
  if (span.first && span.last && *span.last < *span.first) throw bad("the span ends before it starts");
  return span;
}

void FinishSummary::add(const FinishSummary& o) {
  items += o.items, itemsFinished += o.itemsFinished, itemsSkipped += o.itemsSkipped, itemsFailed += o.itemsFailed;
  stepsFinished += o.stepsFinished, imagesWritten += o.imagesWritten, imagesKept += o.imagesKept;
  nonFinitePixels += o.nonFinitePixels, partials += o.partials, pixelBytes += o.pixelBytes;
  storedBytes += o.storedBytes, partialPixels += o.partialPixels;
  seconds = std::max(seconds, o.seconds);
  failures.insert(failures.end(), o.failures.begin(), o.failures.end());
}

}  // namespace kiln::finish
