// SPDX-License-Identifier: Apache-2.0
// The progress bar of kiln finish and kiln explore: plain lines when stderr
// is a file (the last one the summary), a bar redrawn in place on a terminal
// (a pseudo-terminal here), nothing when disabled, and a count past its total
// shown as complete.
#include "kiln_test.h"

#include <fcntl.h>
#include <termios.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <functional>
#include <optional>
#include <regex>
#include <string>

#include "kiln/jobs/progress.h"

namespace kiln::jobs {
namespace {

// What `body` prints on stderr while stderr is a pseudo-terminal (raw, so
// the bytes come back as written). The bar must be made inside `body`: it
// asks isatty when constructed.
std::string onTerminal(const std::function<void()>& body) {
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY);
  if (master < 0 || ::grantpt(master) != 0 || ::unlockpt(master) != 0) throw std::runtime_error("no pseudo-terminal");
  const int slave = ::open(::ptsname(master), O_RDWR | O_NOCTTY);
  if (slave < 0) throw std::runtime_error("cannot open the pseudo-terminal");
  termios raw{};
  ::tcgetattr(slave, &raw);
  ::cfmakeraw(&raw);
  ::tcsetattr(slave, TCSANOW, &raw);
  std::fflush(stderr);
  const int saved = ::dup(2);
  ::dup2(slave, 2);
  std::exception_ptr failure;
  try {
    body();
  } catch (...) {
    failure = std::current_exception();
  }
  std::fflush(stderr);
  ::dup2(saved, 2);
  ::close(saved);
  ::fcntl(master, F_SETFL, O_NONBLOCK);
  std::string out;
  char buffer[4096];
  for (ssize_t n; (n = ::read(master, buffer, sizeof buffer)) > 0;) out.append(buffer, static_cast<std::size_t>(n));
  ::close(slave);
  ::close(master);
  if (failure) std::rethrow_exception(failure);
  return out;
}

std::string bar(int filled) { return std::string(static_cast<std::size_t>(filled), '#') + std::string(static_cast<std::size_t>(30 - filled), '.'); }

TEST(ProgressBar, PlainLinesEndWithTheSummaryLine) {
  ::testing::internal::CaptureStderr();
  {
    ProgressBar progress("finish");
    progress.update(1, 4, "1 written");  // within 5 s of the start: no line
    progress.update(2, 4, "2 written");
    progress.update(4, 4, "4 written, 0 skipped, 0 failed");  // the last: always a line
  }
  const std::string out = ::testing::internal::GetCapturedStderr();
  std::smatch m;
  ASSERT_TRUE(std::regex_match(
      out, m, std::regex(R"(finish: 4/4 \((\d+\.\d) s, (\d+\.\d\d)/s, eta 0 s\) 4 written, 0 skipped, 0 failed\n)")))
      << out;
  const double elapsed = std::stod(m[1]), rate = std::stod(m[2]);
  EXPECT_LT(elapsed, 5.0);
  EXPECT_GT(rate, 0.0);
  // 4 items in `elapsed` (printed to 0.1 s): the rate is at least 4 / (elapsed + 0.05).
  EXPECT_GE(rate, 4 / (elapsed + 0.05) - 0.01);
}

TEST(ProgressBar, DisabledOrEmptyPrintsNothing) {
  ::testing::internal::CaptureStderr();
  {
    ProgressBar off("finish", false);
    off.update(3, 3, "done");
    ProgressBar empty("finish");
    empty.update(0, 0, "nothing to do");
  }
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
  EXPECT_EQ(onTerminal([] {
              ProgressBar off("export", false);
              off.update(1, 2);
              off.update(2, 2);
            }),
            "");
}

TEST(ProgressBar, OnATerminalTheBarFillsInPlaceAndEndsItsLine) {
  // The bar outlives the capture: its line must end at 6/6, not when it is destroyed.
  std::optional<ProgressBar> progress;
  const std::string out = onTerminal([&] {
    progress.emplace("export");
    progress->update(3, 6, "half");
    progress->update(6, 6, "all");
  });
  const std::size_t half = out.find("\rexport [" + bar(15) + "] 3/6 ");
  const std::size_t full = out.find("\rexport [" + bar(30) + "] 6/6 ");
  ASSERT_NE(half, std::string::npos) << out;
  ASSERT_NE(full, std::string::npos) << out;
  EXPECT_LT(half, full);
  EXPECT_NE(out.find(" half\x1b[K"), std::string::npos) << out;
  // The finished bar ends its line, once.
  EXPECT_TRUE(out.ends_with(", eta 0 s all\x1b[K\n")) << out;
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1);
}

// A count past its total (items found after the total was announced) is
// shown as complete: no bar longer than its width, no wrapped-around eta.
// DISABLED: ProgressBar::update does not clamp yet. On a terminal
// `kWidth - filled` goes negative and std::string throws length_error; in
// plain mode 7/5 is not "the last" so no line is printed, and `total - done`
// wraps the eta. Enable once update() clamps done to total.
TEST(ProgressBar, DoneBeyondTotalIsClampedToComplete) {
  ::testing::internal::CaptureStderr();
  {
    ProgressBar progress("finish");
    progress.update(7, 5, "7 written");
  }
  const std::string plain = ::testing::internal::GetCapturedStderr();
  EXPECT_TRUE(std::regex_match(plain, std::regex(R"(finish: 5/5 \(\d+\.\d s, \d+\.\d\d/s, eta 0 s\) 7 written\n)")))
      << plain;
  std::string term;
  EXPECT_NO_THROW(term = onTerminal([] {
                    ProgressBar progress("export");
                    progress.update(7, 5);
                  }));
  EXPECT_NE(term.find("\rexport [" + bar(30) + "] 5/5 "), std::string::npos) << term;
  EXPECT_NE(term.find("eta 0 s"), std::string::npos) << term;
}

}  // namespace
}  // namespace kiln::jobs
