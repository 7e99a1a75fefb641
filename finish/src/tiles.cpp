// SPDX-License-Identifier: Apache-2.0
#include "kiln/finish/tiles.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "kiln/core/error.h"

namespace kiln::finish {

std::vector<ImagePiece> gridTiles(int width, int height, int right, int down) {
  if (right < 1 || down < 1 || right > width || down > height)
    throw InvalidArgument(fmt::format("tiles {}x{}; expected 1..{} across and 1..{} down for a {}x{} image", right,
                                      down, width, height, width, height));
  std::vector<ImagePiece> pieces;
  const auto cut = [](int size, int count, int i) {
    return static_cast<int>(static_cast<long long>(size) * i / count);
  };
  for (int r = 0; r < down; ++r)
    for (int c = 0; c < right; ++c)
      pieces.push_back({fmt::format(".tile{}x{}", c, r),
                        {cut(width, right, c), cut(height, down, r), cut(width, right, c + 1), cut(height, down, r + 1)}});
  return pieces;
}

std::vector<ImagePiece> lonLatWindows(const View& view, double degrees) {
  const Projection p = view.camera.projection;
  if (p != Projection::LonLat && p != Projection::Sphere)
    throw InvalidArgument(fmt::format("view {} '{}': windows need a lonlat or sphere view, not {}", view.id, view.name,
                                      toString(p)));
  const double top = p == Projection::Sphere ? 90.0 : 45.0;
  if (!(degrees > 0) || degrees > 360)
    throw InvalidArgument(fmt::format("window size {} degrees; expected (0, 360]", degrees));
  const double pixelsPerDegreeX = view.width / 360.0, pixelsPerDegreeY = view.height / (2 * top);
  std::vector<ImagePiece> pieces;
  for (double lat = top; lat > -top + 1e-9; lat -= degrees)
    for (double lon = -180; lon < 180 - 1e-9; lon += degrees) {
      const auto x = [&](double l) { return std::clamp(static_cast<int>(std::lround((l + 180) * pixelsPerDegreeX)), 0, view.width); };
      const auto y = [&](double l) { return std::clamp(static_cast<int>(std::lround((top - l) * pixelsPerDegreeY)), 0, view.height); };
      const PixelRect rect{x(lon), y(lat), x(std::min(lon + degrees, 180.0)), y(std::max(lat - degrees, -top))};
      if (rect.empty()) continue;
      pieces.push_back({fmt::format(".lon{:+04.0f}.lat{:+03.0f}", lon, lat), rect});
    }
  return pieces;
}

RgbaImage crop(const RgbaImage& image, const PixelRect& rect) {
  RgbaImage out(rect.width(), rect.height());
  for (int y = 0; y < out.height; ++y)
    std::copy_n(&image.at(rect.x0, rect.y0 + y), out.width, &out.at(0, y));
  return out;
}

}  // namespace kiln::finish
