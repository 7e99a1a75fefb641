// SPDX-License-Identifier: Apache-2.0
#include "cli_support.h"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <cstdio>
#include <exception>
#include <new>

#include <fmt/format.h>

#include "kiln/core/error.h"

namespace kiln::cli {

void progressLine(const std::string& line) { fmt::print(stderr, "kiln: {}\n", line); }

std::vector<std::string> splitList(const std::string& text, char separator) {
  std::vector<std::string> items;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t at = text.find(separator, start);
    const std::string item = text.substr(start, at == std::string::npos ? std::string::npos : at - start);
    if (!item.empty()) items.push_back(item);
    if (at == std::string::npos) break;
    start = at + 1;
  }
  return items;
}

std::vector<int> parsePositiveList(const std::string& text, const char* flag) {
  std::vector<int> values;
  for (const std::string& item : splitList(text)) {
    int v = 0;
    char rest = 0;
    if (std::sscanf(item.c_str(), "%d%c", &v, &rest) != 1 || v < 1)
      throw InvalidArgument(fmt::format("{} '{}': '{}' is not a count; expected whole numbers of at least 1, "
                                        "comma-separated, e.g. 1,16,216", flag, text, item));
    values.push_back(v);
  }
  if (values.empty()) throw InvalidArgument(fmt::format("{} '{}': expected at least one count, e.g. 1,16,216", flag, text));
  return values;
}

std::pair<int, int> parseSize(const std::string& text, const char* flag) {
  int w = 0, h = 0;
  char rest = 0;
  if (std::sscanf(text.c_str(), "%dx%d%c", &w, &h, &rest) != 2 || w < 1 || h < 1)
    throw InvalidArgument(fmt::format("{} '{}': expected WxH with W, H >= 1, e.g. 512x512", flag, text));
  return {w, h};
}

std::pair<double, double> parsePair(const std::string& text, const char* flag) {
  double a = 0, b = 0;
  char rest = 0;
  if (std::sscanf(text.c_str(), "%lf:%lf%c", &a, &b, &rest) != 2)
    throw InvalidArgument(fmt::format("{} '{}': expected LOW:HIGH", flag, text));
  return {a, b};
}

std::pair<int, int> parseIntPair(const std::string& text, const char* flag) {
  int a = 0, b = 0;
  char rest = 0;
  if (std::sscanf(text.c_str(), "%d:%d%c", &a, &b, &rest) != 2)
    throw InvalidArgument(fmt::format("{} '{}': expected I:J", flag, text));
  return {a, b};
}

PixelPrecision parsePrecision(const std::string& text, const char* flag) {
  for (PixelPrecision p : {PixelPrecision::U8, PixelPrecision::U16, PixelPrecision::F16, PixelPrecision::F32})
    if (text == toString(p)) return p;
  throw InvalidArgument(fmt::format("{} '{}': expected u8, u16, f16 or f32", flag, text));
}

std::pair<unsigned, unsigned> parseShare(const std::string& text, const char* flag) {
  unsigned index = 0, count = 0;
  char rest = 0;
  if (std::sscanf(text.c_str(), "%u/%u%c", &index, &count, &rest) != 2 || count == 0 || index >= count)
    throw InvalidArgument(fmt::format("{} '{}': expected I/N with 0 <= I < N", flag, text));
  return {index, count};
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
