// SPDX-License-Identifier: Apache-2.0
// `kiln explore serve`: a small local web server (cpp-httplib) for one
// dependency-free page (explore/web/explorer.html, built in): pick the dump,
// the inner and outer shell, and see the composited range; two files show
// two variables side by side. Pointed at a finish output folder it is a live
// gallery of the newest image of every view.
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace kiln::explore {

struct ServeOptions {
  std::vector<std::filesystem::path> files;  // exploration files (one per variable)
  std::filesystem::path gallery;             // a finish output folder (optional)
  std::string host = "127.0.0.1";            // localhost only by default
  int port = 8765;                           // 0: any free port
  int maxWidth = 1024;                       // layers wider than this are box-filtered down for the browser
  const std::atomic<bool>* stop = nullptr;   // set from a signal handler to stop
  std::function<void(const std::string& url)> onListening;
};

// Blocks until *stop is set; throws IoError when the port cannot be bound.
void serve(const ServeOptions& options);

// The built-in page.
const std::string& explorerPage();

}  // namespace kiln::explore
