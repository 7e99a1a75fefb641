// SPDX-License-Identifier: Apache-2.0
#include "kiln/core/view.h"

#include <cmath>
#include <cstdint>

#include <fmt/format.h>

#include "kiln/core/error.h"
#include "kiln/core/output_names.h"

namespace kiln {
namespace {

// Pixels of one view's image: 16384 x 16384, 4 GiB a float layer.
constexpr std::int64_t kMaxImagePixels = std::int64_t{1} << 28;
// Pixels of all its layers together: 16 shells of 8192 x 4096 fit.
constexpr std::int64_t kMaxLayerPixels = std::int64_t{1} << 30;

bool finite(Vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

[[noreturn]] void fail(const View& view, const std::string& what) {
  throw InvalidArgument(fmt::format("view {} '{}': {}", view.id, view.name, what));
}

}  // namespace

void validate(const View& view) {
  if (const std::string problem = fileStemProblem(view.name); !problem.empty()) fail(view, "name " + problem);
  if (view.width < 1 || view.height < 1 || view.width > kMaxImageSide || view.height > kMaxImageSide)
    fail(view, fmt::format("image size {}x{}; expected 1..{} pixels per side", view.width,
                           view.height, kMaxImageSide));
  if (!(view.step > 0) || !std::isfinite(view.step))
    fail(view, fmt::format("step {}; expected a positive finite world length", view.step));
  if (!(view.opacityUnitLength > 0) || !std::isfinite(view.opacityUnitLength))
    fail(view, fmt::format("opacityUnitLength {}; expected a positive finite world length",
                           view.opacityUnitLength));
  if (!(view.nearDistance >= 0) || !(view.farDistance > view.nearDistance))
    fail(view, fmt::format("near {} / far {}; expected 0 <= near < far", view.nearDistance,
                           view.farDistance));
  // The image's pixels at once: a partial of a whole-sphere view holds all of
  // them (16 bytes each), so a size no machine holds is refused here rather
  // than left to the allocator (which, overcommitted, kills the process).
  if (static_cast<std::int64_t>(view.width) * view.height > kMaxImagePixels)
    fail(view, fmt::format("image size {}x{} is {} pixels; expected at most {} ({} GiB a float layer)", view.width,
                           view.height, static_cast<std::int64_t>(view.width) * view.height, kMaxImagePixels,
                           kMaxImagePixels * 16 >> 30));
  // A brick's partials of every layer are held at once (a shell view's whole
  // image per layer from inside): 2^30 pixels is 16 GiB of float partials.
  const std::int64_t layerPixels = static_cast<std::int64_t>(view.width) * view.height * layerCount(view);
  if (layerPixels > kMaxLayerPixels)
    fail(view, fmt::format("{} layers of {}x{} are {} pixels; expected at most {} over all layers ({} GiB of float "
                           "partials)", layerCount(view), view.width, view.height, layerPixels, kMaxLayerPixels,
                           kMaxLayerPixels * 16 >> 30));
  for (int a = 0; a < 3; ++a)
    if (std::isnan(view.clipBox.lo[a]) || std::isnan(view.clipBox.hi[a]) || !(view.clipBox.lo[a] < view.clipBox.hi[a]))
      fail(view, fmt::format("clip box along axis {} is [{}, {}); expected low < high (either may be infinite)", a,
                             view.clipBox.lo[a], view.clipBox.hi[a]));
  if (!(view.earlyTermination > 0 && view.earlyTermination <= 1))
    fail(view, fmt::format("earlyTermination {}; expected a value in (0, 1]", view.earlyTermination));

  const Camera& cam = view.camera;
  if (!finite(cam.eye) || !finite(cam.lookAt) || !finite(cam.up))
    fail(view, "camera eye, lookAt and up must be finite");
  const Vec3 forward = cam.lookAt - cam.eye;
  if (length(forward) == 0) fail(view, "camera eye equals lookAt; expected distinct points");
  if (length(cross(forward, cam.up)) <= 1e-12 * length(forward) * length(cam.up))
    fail(view, "camera up is parallel to the viewing direction");
  if (static_cast<unsigned>(cam.projection) > 5)
    fail(view, fmt::format("projection {}; expected 0..5", static_cast<unsigned>(cam.projection)));
  if (cam.projection == Projection::Perspective &&
      !(cam.verticalFovDegrees > 0 && cam.verticalFovDegrees < 180))
    fail(view, fmt::format("verticalFovDegrees {}; expected a value in (0, 180)",
                           cam.verticalFovDegrees));
  if (cam.projection == Projection::Orthographic &&
      !(cam.orthoHeight > 0 && std::isfinite(cam.orthoHeight)))
    fail(view, fmt::format("orthoHeight {}; expected a positive finite length", cam.orthoHeight));
  for (std::size_t i = 0; i < view.halfSpaces.size(); ++i)
    if (!finite(view.halfSpaces[i].normal) || !finite(view.halfSpaces[i].point) || length(view.halfSpaces[i].normal) == 0)
      fail(view, fmt::format("half-space {}: expected a finite point and a nonzero finite normal", i));
  const SphereClip& sc = view.sphereClip;
  if (!finite(sc.centre) || !(sc.innerRadius >= 0) || !std::isfinite(sc.innerRadius) || !(sc.outerRadius > sc.innerRadius))
    fail(view, fmt::format("sphere clip radii {} / {}; expected 0 <= inner < outer", sc.innerRadius, sc.outerRadius));
  if (view.shellRadii.size() == 1) fail(view, "one shell radius; expected none, or at least two (layer i is [r_i, r_i+1))");
  for (std::size_t i = 0; i < view.shellRadii.size(); ++i)
    // The last may be infinite (the outermost layer reaches to the domain's
    // end); ascending order leaves no other place for an infinity.
    if (!(view.shellRadii[i] >= 0) || (i > 0 && !(view.shellRadii[i] > view.shellRadii[i - 1])))
      fail(view, fmt::format("shell radius {} is {}; expected ascending radii >= 0", i, view.shellRadii[i]));
  if (static_cast<unsigned>(view.precision) > 3)
    fail(view, fmt::format("pixel precision {}; expected u8, u16, f16 or f32", static_cast<unsigned>(view.precision)));
  if (const std::string problem = outputPatternProblem(view.outputPattern, layerCount(view)); !problem.empty())
    fail(view, problem);
  if (!(view.maxError >= 0) || !std::isfinite(view.maxError))
    fail(view, fmt::format("error budget {}; expected 0 (none) or a positive finite error", view.maxError));
  if (static_cast<unsigned>(view.integration) > 1)
    fail(view, fmt::format("integration {}; expected point-sampled or pre-integrated",
                           static_cast<unsigned>(view.integration)));
  if (view.integration == Integration::PreIntegrated && !view.opacityCorrection)
    fail(view, "pre-integration with opacity correction off; expected opacity correction on (a segment's "
               "integral is exact for its length, so there is nothing to switch off)");
  if (static_cast<unsigned>(view.reconstruction) > 2)
    fail(view, fmt::format("reconstruction {}; expected trilinear, nearest or cubic-bspline",
                           static_cast<unsigned>(view.reconstruction)));
  const Effects& e = view.effects;
  if (e.shading && (!finite(e.lightDirection) || length(e.lightDirection) == 0) && !e.headlight)
    fail(view, "effects: a fixed light needs a nonzero finite direction");
  const auto finiteAtLeast = [](double v, double low) { return v >= low && std::isfinite(v); };
  if (!(finiteAtLeast(e.ambient, 0) && finiteAtLeast(e.diffuse, 0) && finiteAtLeast(e.specular, 0) &&
        finiteAtLeast(e.shininess, 1)))
    fail(view, fmt::format("effects: ambient {}, diffuse {}, specular {}, shininess {}; expected finite ambient, "
                           "diffuse, specular >= 0 and shininess >= 1", e.ambient, e.diffuse, e.specular, e.shininess));
  if (!(e.depthCue >= 0 && e.depthCue <= 1) || !std::isfinite(e.cueNear) || !(e.cueFar > e.cueNear))
    fail(view, fmt::format("effects: depth cue {} from {} to {}; expected a cue in [0, 1] with finite cueNear < cueFar",
                           e.depthCue, e.cueNear, e.cueFar));
  if (!finiteAtLeast(e.highlightWidth, 0) || !isFinite(e.highlight))
    fail(view, fmt::format("effects: highlight width {}; expected a finite width >= 0 and a finite highlight colour",
                           e.highlightWidth));
  const PremultipliedRgba& bg = view.background;
  if (!isFinite(bg) || bg.a < 0 || bg.a > 1 || bg.r > bg.a || bg.g > bg.a || bg.b > bg.a ||
      bg.r < 0 || bg.g < 0 || bg.b < 0)
    fail(view, "background must be premultiplied RGBA with 0 <= r,g,b <= a <= 1");
}

const char* toString(PixelPrecision precision) {
  switch (precision) {
    case PixelPrecision::U8: return "u8";
    case PixelPrecision::U16: return "u16";
    case PixelPrecision::F16: return "f16";
    case PixelPrecision::F32: return "f32";
  }
  return "unknown";
}

const char* toString(Projection projection) {
  switch (projection) {
    case Projection::Perspective: return "perspective";
    case Projection::Orthographic: return "orthographic";
    case Projection::LonLat: return "lonlat";
    case Projection::NorthPole: return "north-pole";
    case Projection::SouthPole: return "south-pole";
    case Projection::Sphere: return "sphere";
  }
  return "unknown";
}

const char* toString(Integration integration) {
  return integration == Integration::PreIntegrated ? "pre-integrated" : "point-sampled";
}

std::optional<Integration> integrationFromString(std::string_view name) {
  for (Integration i : {Integration::PointSampled, Integration::PreIntegrated})
    if (name == toString(i)) return i;
  return std::nullopt;
}

const char* toString(Reconstruction r) {
  switch (r) {
    case Reconstruction::Trilinear: return "trilinear";
    case Reconstruction::Nearest: return "nearest";
    case Reconstruction::CubicBSpline: return "cubic-bspline";
  }
  return "unknown";
}

std::optional<Projection> projectionFromString(std::string_view name) {
  for (unsigned p = 0; p <= static_cast<unsigned>(Projection::Sphere); ++p)
    if (name == toString(static_cast<Projection>(p))) return static_cast<Projection>(p);
  return std::nullopt;
}

const char* projectionNames() { return "perspective, orthographic, lonlat, north-pole, south-pole or sphere"; }

std::pair<View, View> stereoPair(const View& view, double eyeSeparation, double convergenceDistance, double nearRadius) {
  const Camera& c = view.camera;
  const Vec3 forward = normalize(c.lookAt - c.eye), right = normalize(cross(forward, c.up));
  const Vec3 target = c.eye + convergenceDistance * forward;
  View left = view, rightEye = view;
  left.name = view.name + "-left";
  rightEye.name = view.name + "-right";
  rightEye.id = view.id + 1;
  left.camera.eye = c.eye - (0.5 * eyeSeparation) * right;
  rightEye.camera.eye = c.eye + (0.5 * eyeSeparation) * right;
  left.camera.lookAt = rightEye.camera.lookAt = target;
  // One near sphere around the centre eye: both eyes drop the same samples.
  left.sphereClip.centre = rightEye.sphereClip.centre = c.eye;
  left.sphereClip.innerRadius = rightEye.sphereClip.innerRadius = nearRadius;
  validate(left);
  validate(rightEye);
  return {left, rightEye};
}

std::string toString(const View& view) {
  const Camera& c = view.camera;
  return fmt::format("view {} '{}': {} {}x{}, eye {}, lookAt {}, step {:g}, renderer {}, {} partials", view.id,
                     view.name, toString(c.projection),
                     view.width, view.height, toString(c.eye), toString(c.lookAt), view.step, view.renderer,
                     toString(view.precision));
}

}  // namespace kiln
