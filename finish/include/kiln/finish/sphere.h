// SPDX-License-Identifier: Apache-2.0
// Spherical assembly: the lon/lat band (+45..-45) and the two polar caps a
// solver renders from one centre become one equirectangular 360 x 180 image.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "kiln/core/partial_plane.h"
#include "kiln/core/view.h"

namespace kiln::finish {

// Three views from one centre, same orientation, clipping and shells.
struct SphereGroup {
  std::uint32_t band = 0, north = 0, south = 0;  // view ids
  View sphere;  // the assembled image's view: projection Sphere, named "<common prefix>sphere"
};

// Finds every band/north/south triple among the views (each view in at most
// one group). The caps must be square; the sphere is as wide as the band.
std::vector<SphereGroup> findSphereGroups(const std::map<std::uint32_t, View>& views);

// Resamples premultiplied band and caps into a width x width/2 equirectangular
// image (row 0 at +90). Filter: bilinear in each source's pixel grid on
// premultiplied RGBA (no colour bleeds from transparent pixels), longitude
// wrapping in the band, edges clamped; latitudes |lat| <= 45 come from the
// band, the rest from the caps. The error against a direct full-sphere
// render is that of one bilinear resampling (tests/finish/sphere_test.cpp).
RgbaImage assembleSphere(const View& band, const RgbaImage& bandImage, const View& north, const RgbaImage& northImage,
                         const View& south, const RgbaImage& southImage, int width);

}  // namespace kiln::finish
