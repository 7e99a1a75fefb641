// SPDX-License-Identifier: Apache-2.0
#include "kiln/finish/composite.h"

namespace kiln::finish {

RgbaImage compositeFrontToBack(const View& view, const std::vector<const PartialPlane*>& frontToBack) {
  RgbaImage image(view.width, view.height);
  for (const PartialPlane* partial : frontToBack) {
    const PixelRect& r = partial->rect;
#pragma omp parallel for schedule(static)
    for (int y = r.y0; y < r.y1; ++y)
      for (int x = r.x0; x < r.x1; ++x) {
        PremultipliedRgba& dst = image.at(x, y);
        dst = over(dst, partial->at(x, y));
      }
  }
  return image;
}

long long finishOverBackground(const View& view, RgbaImage& image) {
  long long replaced = 0;
  for (PremultipliedRgba& p : image.pixels) {
    if (!isFinite(p)) {
      p = view.background;
      ++replaced;
      continue;
    }
    p = over(p, view.background);
  }
  return replaced;
}

}  // namespace kiln::finish
