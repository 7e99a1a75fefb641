// SPDX-License-Identifier: Apache-2.0
// Cutting finished images into pieces: a tiles_right x tiles_down grid of
// any image, and degree-square windows of lon/lat images (Srend's 35-degree
// sub-windows of shells), each with the file-name suffix it is written under.
#pragma once

#include <string>
#include <vector>

#include "kiln/core/partial_plane.h"
#include "kiln/core/view.h"

namespace kiln::finish {

struct ImagePiece {
  std::string suffix;  // appended to the image's stem, e.g. ".tile1x0" or ".lon-145.lat+45"
  PixelRect rect;      // in the whole image
};

// Column c of `right` spans [c*W/right, (c+1)*W/right): tiles differ by at
// most a pixel and cover the image exactly. Throws InvalidArgument for
// counts below 1 or above the image size.
std::vector<ImagePiece> gridTiles(int width, int height, int right, int down);

// Windows of `degrees` x `degrees` from longitude -180 and the image's top
// latitude (+45 for the band, +90 for the sphere); the last column and row
// may be narrower. Only for LonLat and Sphere views.
std::vector<ImagePiece> lonLatWindows(const View& view, double degrees);

RgbaImage crop(const RgbaImage& image, const PixelRect& rect);

}  // namespace kiln::finish
