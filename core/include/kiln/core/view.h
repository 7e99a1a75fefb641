// SPDX-License-Identifier: Apache-2.0
// A View carries every parameter of one image: the camera, the image size,
// the sample lattice and opacity model, clipping, and what the finish job
// needs (name, background). It travels inside every dump, so a finish job
// needs nothing but the dump files.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>
#include <string>
#include <utility>
#include <vector>

#include "kiln/core/geometry.h"
#include "kiln/core/pixel.h"

namespace kiln {

// Perspective and orthographic cameras; and views from a centre (the eye)
// in every direction: the lon/lat band (latitudes +45..-45, longitudes
// -180..180, row 0 at +45) and the two polar caps as square azimuthal
// equidistant images (colatitude 45 degrees at the middle of each edge), so
// no rank oversamples near a pole. For these, `up` is the north axis and
// lookAt - eye points at longitude 0. `Sphere` is the whole sphere in one
// equirectangular image (latitudes +90..-90), for targets such as Science On
// a Sphere; it oversamples the poles, which the band + caps avoid.
enum class Projection : std::uint8_t {
  Perspective = 0,
  Orthographic = 1,
  LonLat = 2,
  NorthPole = 3,
  SouthPole = 4,
  Sphere = 5
};

const char* toString(Projection projection);
// "perspective", "orthographic", "lonlat", "north-pole", "south-pole", "sphere".
std::optional<Projection> projectionFromString(std::string_view name);
const char* projectionNames();  // the list above, for error messages

// Keeps the points p with dot(normal, p - point) >= 0: hemispheres and
// octants are one or three of these.
struct HalfSpace {
  Vec3 normal;
  Vec3 point;
  friend bool operator==(const HalfSpace&, const HalfSpace&) = default;
};

// Keeps the points with innerRadius <= |p - centre| < outerRadius: a ball,
// a shell, or (inner radius only) a near clipping sphere.
struct SphereClip {
  Vec3 centre{0, 0, 0};
  double innerRadius = 0;
  double outerRadius = Box3::kInf;
  bool active() const { return innerRadius > 0 || outerRadius < Box3::kInf; }
  friend bool operator==(const SphereClip&, const SphereClip&) = default;
};

// How partial-plane pixels are stored in dumps. 8-bit partials bias every
// later composite (each of many layers rounds), so half float is the default.
enum class PixelPrecision : std::uint8_t { U8 = 0, U16 = 1, F16 = 2, F32 = 3 };

const char* toString(PixelPrecision precision);

// How the renderer reconstructs the field between cell centres. Cubic is the
// uniform cubic B-spline (smooth, never overshoots; reads two cells around a
// sample, so partition invariance needs ghostWidth >= 2).
enum class Reconstruction : std::uint8_t { Trilinear = 0, Nearest = 1, CubicBSpline = 2 };
const char* toString(Reconstruction reconstruction);

// How the colour between two samples is found. Point sampling classifies
// each sample and takes it for the whole step; pre-integration (Engel, Kraus
// and Ertl 2001) takes the exact emission-absorption integral of the step,
// with the value going linearly from the sample at its front to the one at
// its back, from a table over (front, back) built once per view: a narrow
// peak of the transfer function is never stepped over. Scalar cells only.
enum class Integration : std::uint8_t { PointSampled = 0, PreIntegrated = 1 };
const char* toString(Integration integration);
// "point-sampled", "pre-integrated".
std::optional<Integration> integrationFromString(std::string_view name);

// Optional effects a view may ask for; a view asking for none renders with
// the plain emission-absorption kernel and pays nothing for the others.
struct Effects {
  // Gradient shading (Blinn-Phong on the reconstructed field's gradient, the
  // normal pointing out of dense material): a headlight (light along the ray,
  // both sides lit) or a fixed world-space direction (the side facing it).
  bool shading = false;
  bool headlight = true;
  Vec3 lightDirection{0, 0, 1};  // towards the light, when not a headlight
  float ambient = 0.35f, diffuse = 0.65f, specular = 0.25f, shininess = 24.0f;
  // Depth cueing: colour fades by up to `depthCue` from cueNear to cueFar (ray distance).
  float depthCue = 0;
  double cueNear = 0, cueFar = 1;
  // Maximum-intensity projection: the brightest value along each ray, grey,
  // instead of emission-absorption (the other effects then do not apply);
  // the finish job combines partials by max.
  bool maximumIntensity = false;
  // Clip-plane highlight: samples within this distance of a half-space's
  // plane take the highlight colour (premultiplied) over their own.
  double highlightWidth = 0;
  PremultipliedRgba highlight{0.9f, 0.9f, 0.2f, 0.9f};

  bool any() const { return shading || depthCue > 0 || maximumIntensity || highlightWidth > 0; }
  friend bool operator==(const Effects&, const Effects&) = default;
};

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
  // Samples outside the clip box (half-open), a half-space or the sphere clip are skipped.
  Box3 clipBox = Box3::everything();
  std::vector<HalfSpace> halfSpaces;
  SphereClip sphereClip;
  // Shell layers: radii r0 < r1 < ... around sphereClip.centre; layer i holds
  // the samples with r_i <= r < r_{i+1} and is a partial plane of its own.
  std::vector<double> shellRadii;
  // A ray stops once its accumulated opacity reaches this, and is then
  // opaque (alpha 1, for every split of the grid alike; its colour within
  // 1 - earlyTermination of the full integral). 1 disables it.
  double earlyTermination = 0.999;
  // The finish job composites the image over this background.
  PremultipliedRgba background{0, 0, 0, 1};
  // Storage precision of this view's partials in dumps.
  PixelPrecision precision = PixelPrecision::F16;
  // Accuracy and effects (format 1.2).
  Reconstruction reconstruction = Reconstruction::Trilinear;
  bool opacityCorrection = true;  // false: table alphas are used per sample whatever the step (the common shortcut)
  Integration integration = Integration::PointSampled;  // format 1.4
  // Error budget (format 1.4): 0 takes every sample of the lattice. Above 0,
  // each pixel's premultiplied channels are to stay within this of the
  // converged render of the same cells (the step -> 0 limit), and the
  // renderer steps 2, 4 or 8 lattice samples at a time where its estimate of
  // the error per block of cells allows (render/plugins/raycast/step_levels.h;
  // the steps stay on the view's lattice, so bricks still agree). The
  // lattice step is the finest it takes: a budget below that step's own
  // error is not met (RenderStats counts such blocks).
  double maxError = 0;
  Effects effects;
  // Finished image names, without extension: `{view}`, `{dump}` (6 digits),
  // `{layer}` (2 digits), may hold subfolders. Empty: "{view}.{dump}", or
  // "{view}.layer{layer}.{dump}" for a layered view.
  std::string outputPattern;

  friend bool operator==(const View&, const View&) = default;
};

// The largest image side a view may have (validate).
inline constexpr int kMaxImageSide = 1 << 16;

// Throws InvalidArgument naming the view and the offending field.
void validate(const View& view);

// Number of partial-plane layers a view has (1 without shells).
inline std::uint32_t layerCount(const View& view) {
  return view.shellRadii.size() < 2 ? 1u : static_cast<std::uint32_t>(view.shellRadii.size() - 1);
}

// Whether the camera sees from a centre in every direction (lon/lat, poles).
inline bool fromCentre(Projection p) {
  return p == Projection::LonLat || p == Projection::NorthPole || p == Projection::SouthPole || p == Projection::Sphere;
}

// A stereo pair from one view: eyes offset by +-eyeSeparation/2 along the
// camera's right axis, both aimed at the point convergenceDistance ahead, and
// a common near clipping sphere of nearRadius around the centre eye, so both
// eyes sample alike. Names get "-left"/"-right"; ids are id and id + 1.
std::pair<View, View> stereoPair(const View& view, double eyeSeparation, double convergenceDistance, double nearRadius);

std::string toString(const View& view);

// Image names from outputPattern: kiln/core/output_names.h.

}  // namespace kiln
