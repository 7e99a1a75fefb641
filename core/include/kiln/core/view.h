// SPDX-License-Identifier: Apache-2.0
// A View carries every parameter of one image: the camera, the image size,
// the sample lattice and opacity model, clipping, and what the finish job
// needs (name, background). It travels inside every dump, so a finish job
// needs nothing but the dump files.
#pragma once

#include <cstdint>
#include <string>

#include "kiln/core/geometry.h"
#include "kiln/core/pixel.h"

namespace kiln {

enum class Projection : std::uint8_t { Perspective = 0, Orthographic = 1 };

// How partial-plane pixels are stored in dumps. 8-bit partials bias every
// later composite (each of many layers rounds), so half float is the default.
enum class PixelPrecision : std::uint8_t { U8 = 0, U16 = 1, F16 = 2, F32 = 3 };

const char* toString(PixelPrecision precision);

struct Camera {
  Projection projection = Projection::Perspective;
  Vec3 eye{0, -3.5, 1.2};
  Vec3 lookAt{0, 0, 0};
  Vec3 up{0, 0, 1};
  double verticalFovDegrees = 30;  // perspective only
  double orthoHeight = 2;          // orthographic only: world height of the image

  friend bool operator==(const Camera&, const Camera&) = default;
};

struct View {
  std::uint32_t id = 0;
  std::string name = "view";  // output images are <name>.<dump>.<ext>
  std::string renderer = "raycast";
  Camera camera;
  int width = 512;
  int height = 512;

  // Sample lattice: along each ray, samples sit at t = k * step (k integer,
  // t measured from the ray origin in world units), the same in every brick.
  double step = 0.01;
  // Opacity model: a transfer function's alpha is the opacity of a segment of
  // this world length; a step s uses 1 - (1 - alpha)^(s / opacityUnitLength).
  double opacityUnitLength = 0.01;
  // Samples are taken for nearDistance <= t < farDistance.
  double nearDistance = 0;
  double farDistance = Box3::kInf;
  // Samples outside the clip box (half-open) are skipped.
  Box3 clipBox = Box3::everything();
  // A ray stops once its accumulated opacity reaches this; 1 disables it.
  double earlyTermination = 0.999;
  // The finish job composites the image over this background.
  PremultipliedRgba background{0, 0, 0, 1};
  // Storage precision of this view's partials in dumps.
  PixelPrecision precision = PixelPrecision::F16;

  friend bool operator==(const View&, const View&) = default;
};

// Throws InvalidArgument naming the view and the offending field.
void validate(const View& view);

std::string toString(const View& view);

}  // namespace kiln
