// SPDX-License-Identifier: Apache-2.0
#include "cli_support.h"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <cstdint>
#include <cstdio>
#include <exception>
#include <limits>
#include <new>
#include <optional>
#include <string_view>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "kiln/core/error.h"
#include "kiln/core/whole_numbers.h"

namespace kiln::cli {
namespace {

constexpr int kMostInt = std::numeric_limits<int>::max();

}  // namespace

void progressLine(const std::string& line) { fmt::print(stderr, "kiln: {}\n", line); }

std::vector<std::string> splitList(const std::string& text, char separator) {
  std::vector<std::string> items;
  for (std::string_view field : splitFields(text, separator))
    if (!field.empty()) items.emplace_back(field);
  return items;
}

std::vector<int> parsePositiveList(const std::string& text, const char* flag) {
  std::vector<int> values;
  for (const std::string& item : splitList(text)) {
    const std::optional<int> v = wholeInt(item, 1);
    if (!v)
      throw InvalidArgument(fmt::format("{} '{}': '{}' is not a count; expected whole numbers from 1 to {}, "
                                        "comma-separated, e.g. 1,16,216", flag, text, item, kMostInt));
    values.push_back(*v);
  }
  if (values.empty()) throw InvalidArgument(fmt::format("{} '{}': expected at least one count, e.g. 1,16,216", flag, text));
  return values;
}

std::pair<int, int> parseSize(const std::string& text, const char* flag, int least) {
  const std::vector<std::string_view> f = splitFields(text, 'x');
  const std::optional<int> w = f.size() == 2 ? wholeInt(f[0], least) : std::nullopt;
  const std::optional<int> h = f.size() == 2 ? wholeInt(f[1], least) : std::nullopt;
  if (!w || !h)
    throw InvalidArgument(fmt::format("{} '{}': expected WxH with W, H >= {} (whole numbers up to {}), e.g. 512x512",
                                      flag, text, least, kMostInt));
  return {*w, *h};
}

std::pair<double, double> parsePair(const std::string& text, const char* flag) {
  const std::vector<std::string_view> f = splitFields(text, ':');
  const std::optional<double> a = f.size() == 2 ? wholeFiniteNumber(f[0]) : std::nullopt;
  const std::optional<double> b = f.size() == 2 ? wholeFiniteNumber(f[1]) : std::nullopt;
  if (!a || !b) throw InvalidArgument(fmt::format("{} '{}': expected LOW:HIGH, two finite numbers", flag, text));
  return {*a, *b};
}

std::pair<int, int> parseIntPair(const std::string& text, const char* flag) {
  const std::vector<std::string_view> f = splitFields(text, ':');
  const std::optional<int> a = f.size() == 2 ? wholeInt(f[0]) : std::nullopt;
  const std::optional<int> b = f.size() == 2 ? wholeInt(f[1]) : std::nullopt;
  if (!a || !b) throw InvalidArgument(fmt::format("{} '{}': expected I:J, two whole numbers", flag, text));
  return {*a, *b};
}

std::array<double, 3> parseTriple(const std::string& text, const char* flag, const char* shape, double low, double high,
                                  bool aboveLow) {
  const std::vector<std::string_view> f = splitFields(text, ',');
  std::array<double, 3> values{};
  for (std::size_t i = 0; i < values.size(); ++i) {
    const std::optional<double> v = f.size() == 3 ? wholeFiniteNumber(f[i]) : std::nullopt;
    if (!v || !(aboveLow ? *v > low : *v >= low) || !(*v <= high))
      throw InvalidArgument(aboveLow && high == std::numeric_limits<double>::max()
                                ? fmt::format("{} '{}': expected {}, three finite numbers > {:g}", flag, text, shape, low)
                                : fmt::format("{} '{}': expected {} in {:g}..{:g}", flag, text, shape, low, high));
    values[i] = *v;
  }
  return values;
}

PixelPrecision parsePrecision(const std::string& text, const char* flag) {
  for (PixelPrecision p : {PixelPrecision::U8, PixelPrecision::U16, PixelPrecision::F16, PixelPrecision::F32})
    if (text == toString(p)) return p;
  throw InvalidArgument(fmt::format("{} '{}': expected u8, u16, f16 or f32", flag, text));
}

std::pair<unsigned, unsigned> parseShare(const std::string& text, const char* flag) {
  constexpr std::int64_t most = std::numeric_limits<unsigned>::max();
  const std::vector<std::string_view> f = splitFields(text, '/');
  const std::optional<std::int64_t> count = f.size() == 2 ? wholeInteger(f[1], 1, most) : std::nullopt;
  const std::optional<std::int64_t> index = count ? wholeInteger(f[0], 0, *count - 1) : std::nullopt;
  if (!index)
    throw InvalidArgument(fmt::format("{} '{}': expected I/N, whole numbers with 0 <= I < N <= {}", flag, text, most));
  return {static_cast<unsigned>(*index), static_cast<unsigned>(*count)};
}

std::optional<int> parseCommandLine(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
    return std::nullopt;
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;  // exit() prints the help, the version or the error
  }
}

int runCommand(const char* name, const std::function<int()>& body) {
  try {
    return body();
  } catch (const Error& e) {
    fmt::print(stderr, "kiln {}: {}\n", name, e.what());
    return 2;
  } catch (const std::bad_alloc&) {
    fmt::print(stderr, "kiln {}: out of memory\n", name);
    return 3;
  } catch (const std::exception& e) {
    fmt::print(stderr, "kiln {}: internal error: {}\n", name, e.what());
    return 3;
  }
}

void keepFreedImagesInTheHeap() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
#endif
}

}  // namespace kiln::cli
