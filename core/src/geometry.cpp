// SPDX-License-Identifier: Apache-2.0
#include "kiln/core/geometry.h"

#include <fmt/format.h>

namespace kiln {

std::string toString(Vec3 v) { return fmt::format("({:g}, {:g}, {:g})", v.x, v.y, v.z); }

std::string toString(const Box3& box) {
  return fmt::format("[{:g},{:g})x[{:g},{:g})x[{:g},{:g})", box.lo.x, box.hi.x, box.lo.y, box.hi.y,
                     box.lo.z, box.hi.z);
}

std::string toString(const PixelRect& rect) {
  return fmt::format("[{},{})x[{},{})", rect.x0, rect.x1, rect.y0, rect.y1);
}

}  // namespace kiln
