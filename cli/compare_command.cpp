// SPDX-License-Identifier: Apache-2.0
// kiln compare A B [--tolerance T]
#include <algorithm>
#include <cmath>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli_support.h"
#include "kiln/core/error.h"
#include "kiln/formats/image_io.h"

int main(int argc, char** argv) {
  CLI::App app{"Largest per-channel difference of two images; exit 1 above the tolerance", "kiln compare"};
  std::string a, b;
  double tolerance = 1.0 / 255;
  app.add_option("A", a, "Image")->required();
  app.add_option("B", b, "Image")->required();
  app.add_option("--tolerance", tolerance, "Largest allowed difference (0..1)")->capture_default_str();
  if (const std::optional<int> status = kiln::cli::parseCommandLine(app, argc, argv)) return *status;
  return kiln::cli::runCommand("compare", [&] {
    const kiln::RgbaImage x = kiln::formats::readImage(a), y = kiln::formats::readImage(b);
    if (x.width != y.width || x.height != y.height)
      throw kiln::InvalidArgument(fmt::format("{} is {}x{} but {} is {}x{}", a, x.width, x.height, b, y.width, y.height));
    double worst = 0;
    long long over = 0, nonFinite = 0;
    for (std::size_t i = 0; i < x.pixels.size(); ++i) {
      const kiln::PremultipliedRgba &p = x.pixels[i], &q = y.pixels[i];
      if (!kiln::isFinite(p) || !kiln::isFinite(q)) {
        ++nonFinite;
        continue;
      }
      const double d = std::max({std::abs(p.r - q.r), std::abs(p.g - q.g), std::abs(p.b - q.b), std::abs(p.a - q.a)});
      worst = std::max(worst, d);
      over += d > tolerance + 1e-6;  // 8-bit files: allow for float rounding of a whole step
    }
    fmt::print("{} vs {}: max channel difference {:.5f} ({:.2f}/255), {} of {} pixels above {:.5f}{}\n", a, b, worst,
               worst * 255, over, x.pixels.size(), tolerance,
               nonFinite ? fmt::format(", {} pixels not finite", nonFinite) : "");
    return worst <= tolerance + 1e-6 && nonFinite == 0 ? 0 : 1;
  });
}
