// SPDX-License-Identifier: Apache-2.0
#include "kiln/jobs/progress.h"

#include <algorithm>
#include <cstdio>

#include <fmt/format.h>
#include <unistd.h>

namespace kiln::jobs {

ProgressBar::ProgressBar(std::string label, bool enabled)
    : label_(std::move(label)),
      enabled_(enabled),
      terminal_(::isatty(::fileno(stderr)) == 1),
      start_(std::chrono::steady_clock::now()),
      lastLine_(start_) {}

ProgressBar::~ProgressBar() { close(); }

void ProgressBar::update(std::size_t done, std::size_t total, std::string_view detail) {
  if (!enabled_ || total == 0) return;
  // A caller that counts past the total (an item retried, a total
  // estimated low) is complete, not a negative bar or a wrapped eta.
  done = std::min(done, total);
  const auto now = std::chrono::steady_clock::now();
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double rate = elapsed > 0 ? static_cast<double>(done) / elapsed : 0;
  const double eta = rate > 0 ? static_cast<double>(total - done) / rate : 0;
  const std::string timing = fmt::format("{:.1f} s, {:.2f}/s, eta {:.0f} s", elapsed, rate, eta);
  if (terminal_) {
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(kWidth * done / total);
    fmt::print(stderr, "\r{} [{}{}] {}/{} {} {}\x1b[K", label_, std::string(static_cast<std::size_t>(filled), '#'),
               std::string(static_cast<std::size_t>(kWidth - filled), '.'), done, total, timing, detail);
    std::fflush(stderr);
    open_ = true;
    if (done == total) close();
    return;
  }
  if (done != total && now - lastLine_ < std::chrono::seconds(5)) return;
  lastLine_ = now;
  fmt::print(stderr, "{}: {}/{} ({}) {}\n", label_, done, total, timing, detail);
}

void ProgressBar::close() {
  if (open_) fmt::print(stderr, "\n");
  open_ = false;
}

}  // namespace kiln::jobs
