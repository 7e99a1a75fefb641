// SPDX-License-Identifier: Apache-2.0
#include "kiln/formats/view_record.h"

#include "kiln/core/error.h"
#include "record_codecs.h"
#include "record_framing.h"

namespace kiln::formats {
namespace detail {

View decodeViewPayload(ByteReader& r) {
  View v;
  v.id = r.get<std::uint32_t>("view id");
  v.name = r.getString("view name");
  v.renderer = r.getString("view renderer");
  const auto projection = r.get<std::uint8_t>("camera projection");
  if (projection > 5) r.fail(fmt::format("camera projection {}; expected 0..5", projection));
  v.camera.projection = static_cast<Projection>(projection);
  v.camera.eye = getVec3(r, "camera eye");
  v.camera.lookAt = getVec3(r, "camera lookAt");
  v.camera.up = getVec3(r, "camera up");
  v.camera.verticalFovDegrees = r.get<double>("camera fov");
  v.camera.orthoHeight = r.get<double>("camera orthoHeight");
  v.width = r.get<std::int32_t>("image width");
  v.height = r.get<std::int32_t>("image height");
  v.step = r.get<double>("step");
  v.opacityUnitLength = r.get<double>("opacityUnitLength");
  v.nearDistance = r.get<double>("near");
  v.farDistance = r.get<double>("far");
  v.clipBox = getBox(r, "clip box");
  v.earlyTermination = r.get<double>("earlyTermination");
  v.background = r.get<PremultipliedRgba>("background");
  const auto precision = r.get<std::uint8_t>("pixel precision");
  if (precision > 3) r.fail(fmt::format("pixel precision {}; expected 0..3 (u8, u16, f16, f32)", precision));
  v.precision = static_cast<PixelPrecision>(precision);
  const auto halfSpaces = r.get<std::uint32_t>("half-space count");
  if (halfSpaces > 64) r.fail(fmt::format("{} half-spaces; expected at most 64", halfSpaces));
  for (std::uint32_t i = 0; i < halfSpaces; ++i) {
    HalfSpace h;
    h.normal = getVec3(r, "half-space normal");
    h.point = getVec3(r, "half-space point");
    v.halfSpaces.push_back(h);
  }
  v.sphereClip.centre = getVec3(r, "sphere clip centre");
  v.sphereClip.innerRadius = r.get<double>("sphere clip inner radius");
  v.sphereClip.outerRadius = r.get<double>("sphere clip outer radius");
  const auto radii = r.get<std::uint32_t>("shell radius count");
  if (radii > 65536) r.fail(fmt::format("{} shell radii; expected at most 65536", radii));
  for (std::uint32_t i = 0; i < radii; ++i) v.shellRadii.push_back(r.get<double>("shell radius"));
  // Format 1.1 appended the output-name pattern; a 1.0 record ends here.
  if (r.remaining() > 0) v.outputPattern = r.getString("output pattern");
  // Format 1.2 appended accuracy and effects; older records keep the defaults.
  if (r.remaining() > 0) {
    const auto reconstruction = r.get<std::uint8_t>("reconstruction");
    if (reconstruction > 2) r.fail(fmt::format("reconstruction {}; expected 0..2", reconstruction));
    v.reconstruction = static_cast<Reconstruction>(reconstruction);
    v.opacityCorrection = r.get<std::uint8_t>("opacity correction") != 0;
    const auto flags = r.get<std::uint8_t>("effect flags");
    Effects& e = v.effects;
    e.shading = flags & 1, e.headlight = flags & 2, e.maximumIntensity = flags & 4;
    e.lightDirection = getVec3(r, "light direction");
    for (float* f : {&e.ambient, &e.diffuse, &e.specular, &e.shininess, &e.depthCue}) *f = r.get<float>("effect parameter");
    e.cueNear = r.get<double>("depth cue near");
    e.cueFar = r.get<double>("depth cue far");
    e.highlightWidth = r.get<double>("highlight width");
    e.highlight = r.get<PremultipliedRgba>("highlight colour");
  }
  // Format 1.4 appended the integration; older records point-sample.
  if (r.remaining() > 0) {
    const auto integration = r.get<std::uint8_t>("integration");
    if (integration > 1) r.fail(fmt::format("integration {}; expected 0 (point-sampled) or 1 (pre-integrated)", integration));
    v.integration = static_cast<Integration>(integration);
    v.maxError = r.get<double>("error budget");
  }
  return v;
}

}  // namespace detail

std::vector<std::byte> encodeViewRecord(const View& v) {
  using namespace detail;
  validate(v);
  return makeRecord(RecordType::View, [&](ByteWriter& w) {
    w.put(v.id);
    w.putString(v.name);
    w.putString(v.renderer);
    w.put(static_cast<std::uint8_t>(v.camera.projection));
    putVec3(w, v.camera.eye);
    putVec3(w, v.camera.lookAt);
    putVec3(w, v.camera.up);
    w.put(v.camera.verticalFovDegrees);
    w.put(v.camera.orthoHeight);
    w.put(static_cast<std::int32_t>(v.width));
    w.put(static_cast<std::int32_t>(v.height));
    w.put(v.step);
    w.put(v.opacityUnitLength);
    w.put(v.nearDistance);
    w.put(v.farDistance);
    putBox(w, v.clipBox);
    w.put(v.earlyTermination);
    w.put(v.background);
    w.put(static_cast<std::uint8_t>(v.precision));
    w.put(static_cast<std::uint32_t>(v.halfSpaces.size()));
    for (const HalfSpace& h : v.halfSpaces) {
      putVec3(w, h.normal);
      putVec3(w, h.point);
    }
    putVec3(w, v.sphereClip.centre);
    w.put(v.sphereClip.innerRadius);
    w.put(v.sphereClip.outerRadius);
    w.put(static_cast<std::uint32_t>(v.shellRadii.size()));
    for (double radius : v.shellRadii) w.put(radius);
    w.putString(v.outputPattern);
    // Format 1.2: reconstruction, opacity correction, effects.
    const Effects& e = v.effects;
    w.put(static_cast<std::uint8_t>(v.reconstruction));
    w.put(static_cast<std::uint8_t>(v.opacityCorrection));
    w.put(static_cast<std::uint8_t>((e.shading ? 1 : 0) | (e.headlight ? 2 : 0) | (e.maximumIntensity ? 4 : 0)));
    putVec3(w, e.lightDirection);
    for (float f : {e.ambient, e.diffuse, e.specular, e.shininess, e.depthCue}) w.put(f);
    w.put(e.cueNear);
    w.put(e.cueFar);
    w.put(e.highlightWidth);
    w.put(e.highlight);
    w.put(static_cast<std::uint8_t>(v.integration));  // format 1.4
    w.put(v.maxError);
  });
}

View decodeViewRecord(std::span<const std::byte> record, const std::string& source, std::uint64_t offset) {
  std::uint32_t id = 0;
  if (record.size() >= detail::kRecordHeaderBytes + 4) std::memcpy(&id, record.data() + detail::kRecordHeaderBytes, 4);
  detail::ByteReader body =
      detail::checkedPayload(record, offset, RecordType::View, source, fmt::format("view {}", id));
  View v = detail::decodeViewPayload(body);
  if (body.remaining() != 0) body.fail(fmt::format("view record has {} unread bytes", body.remaining()));
  try {
    validate(v);
  } catch (const InvalidArgument& ex) {
    body.fail(ex.what());
  }
  return v;
}

}  // namespace kiln::formats
