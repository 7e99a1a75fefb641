// SPDX-License-Identifier: Apache-2.0
// Helpers shared by the test suites: temporary folders, the one image
// difference, error-message matching.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "kiln/core/partial_plane.h"
#include "kiln/core/view.h"

namespace kiln::testing {

// A fresh folder under $TMPDIR (or /tmp), removed with everything in it.
class TempFolder {
 public:
  TempFolder() {
    const char* base = std::getenv("TMPDIR");
    std::string pattern = std::string(base && *base ? base : "/tmp") + "/kiln-test-XXXXXX";
    if (!mkdtemp(pattern.data())) throw std::runtime_error("mkdtemp failed for " + pattern);
    path_ = pattern;
  }
  ~TempFolder() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempFolder(const TempFolder&) = delete;
  TempFolder& operator=(const TempFolder&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// The largest per-channel difference of two images: +infinity when their
// sizes differ or a channel of either is not finite, so a test comparing
// with a tolerance fails then instead of passing over NaN.
float maxDifference(const RgbaImage& a, const RgbaImage& b);

// Fails the test unless `statement` throws E with a message containing every
// one of the given substrings.
#define KILN_EXPECT_THROW_WITH(statement, E, ...)                                                     \
  EXPECT_THAT([&] { statement; }, ::testing::ThrowsMessage<E>(::testing::AllOf(__VA_ARGS__)))

}  // namespace kiln::testing

namespace kiln {
// Short names for parameterized tests instead of a byte dump.
inline void PrintTo(const View& view, std::ostream* os) { *os << toString(view); }
}  // namespace kiln
