// SPDX-License-Identifier: Apache-2.0
// Progress of long commands on stderr: a bar redrawn in place on a
// terminal, plain lines (at most every few seconds, and the last) otherwise.
#pragma once

#include <chrono>
#include <cstddef>
#include <string>
#include <string_view>

namespace kiln::jobs {

class ProgressBar {
 public:
  // `enabled` false prints nothing (e.g. MPI ranks other than 0).
  explicit ProgressBar(std::string label, bool enabled = true);
  ~ProgressBar();
  void update(std::size_t done, std::size_t total, std::string_view detail = {});
  // Ends the bar's line on a terminal.
  void close();

 private:
  std::string label_;
  bool enabled_, terminal_, open_ = false;
  std::chrono::steady_clock::time_point start_, lastLine_;
};

}  // namespace kiln::jobs
