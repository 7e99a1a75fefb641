// SPDX-License-Identifier: Apache-2.0
#include "kiln/formats/views_file.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "kiln/core/error.h"

namespace kiln::formats {
namespace fs = std::filesystem;
namespace {

Vec3 domainPoint(const toml::node* node, const Box3& d, const std::string& where) {
  const toml::array* a = node ? node->as_array() : nullptr;
  if (!a || a->size() != 3) throw InvalidArgument(fmt::format("{}: expected [x, y, z] (fractions of the domain)", where));
  Vec3 f;
  for (int i = 0; i < 3; ++i) {
    const auto v = (*a)[static_cast<std::size_t>(i)].value<double>();
    if (!v) throw InvalidArgument(fmt::format("{}: element {} is not a number", where, i));
    f[i] = d.lo[i] + *v * (d.hi[i] - d.lo[i]);
  }
  return f;
}

}  // namespace

View obliqueView(const Box3& d, double cell, int width, int height) {
  View v;
  v.name = "oblique";
  const Vec3 centre = 0.5 * (d.lo + d.hi);
  const double radius = 0.5 * length(d.hi - d.lo);
  v.camera.projection = Projection::Perspective;
  v.camera.verticalFovDegrees = 30;
  v.camera.lookAt = centre;
  const double fit = std::min(1.0, static_cast<double>(width) / height);
  const double distance = 1.05 * radius / std::sin(0.5 * v.camera.verticalFovDegrees * fit * std::numbers::pi / 180);
  v.camera.eye = centre + distance * normalize(Vec3{-0.55, -1.0, 0.75});
  v.camera.up = {0, 0, 1};
  v.width = width;
  v.height = height;
  v.step = 0.5 * cell;
  v.opacityUnitLength = cell;
  return v;
}

std::vector<View> loadViews(const fs::path& path, const Box3& domain, double cell, int defaultWidth, int defaultHeight,
                            const std::function<void(const std::string&)>& warn) {
  toml::table doc;
  try {
    doc = toml::parse_file(path.string());
  } catch (const toml::parse_error& e) {
    throw InvalidArgument(fmt::format("{}:{}: {}", path.string(), e.source().begin.line, e.description()));
  }
  const toml::array* list = doc["view"].as_array();
  if (!list || list->empty()) throw InvalidArgument(fmt::format("{}: no [[view]] tables", path.string()));
  static const std::set<std::string> known{"name",  "projection", "eye",       "look_at",    "up",
                                           "fov",   "height_fraction", "width", "height",   "step",
                                           "precision", "background", "near", "half_spaces", "sphere",
                                           "shells", "output", "reconstruction", "opacity_correction", "integration", "error",
                                           "effects"};
  std::vector<View> views;
  for (std::size_t i = 0; i < list->size(); ++i) {
    const toml::table* t = (*list)[i].as_table();
    if (!t) throw InvalidArgument(fmt::format("{}: view {} is not a table", path.string(), i));
    View v = obliqueView(domain, cell, defaultWidth, defaultHeight);
    v.id = static_cast<std::uint32_t>(i);
    v.name = t->get_as<std::string>("name") ? t->get_as<std::string>("name")->get() : fmt::format("view{}", i);
    const std::string where = fmt::format("{}: view {} '{}'", path.string(), i, v.name);
    for (const auto& [key, value] : *t)
      if (!known.count(std::string(key.str())))
        warn(fmt::format("{}: unknown key '{}' ignored", where, key.str()));
    const std::string projection = t->get_as<std::string>("projection") ? t->get_as<std::string>("projection")->get() : "perspective";
    const std::optional<Projection> parsed = projectionFromString(projection);
    if (!parsed)
      throw InvalidArgument(fmt::format("{}: projection '{}'; expected {}", where, projection, projectionNames()));
    v.camera.projection = *parsed;
    v.outputPattern = (*t)["output"].value_or(std::string());
    if (t->contains("eye")) v.camera.eye = domainPoint(t->get("eye"), domain, where + ": eye");
    if (t->contains("look_at")) v.camera.lookAt = domainPoint(t->get("look_at"), domain, where + ": look_at");
    if (const toml::array* up = (*t)["up"].as_array(); up && up->size() == 3)
      v.camera.up = {(*up)[0].value_or(0.0), (*up)[1].value_or(0.0), (*up)[2].value_or(0.0)};
    v.camera.verticalFovDegrees = (*t)["fov"].value_or(v.camera.verticalFovDegrees);
    const double largest = std::max({domain.hi.x - domain.lo.x, domain.hi.y - domain.lo.y, domain.hi.z - domain.lo.z});
    v.camera.orthoHeight = (*t)["height_fraction"].value_or(1.2) * largest;
    v.width = (*t)["width"].value_or(defaultWidth);
    v.height = (*t)["height"].value_or(defaultHeight);
    v.step = (*t)["step"].value_or(0.5) * cell;
    v.nearDistance = (*t)["near"].value_or(0.0);
    const std::string precision = (*t)["precision"].value_or(std::string("f16"));
    if (precision == "u8") v.precision = PixelPrecision::U8;
    else if (precision == "u16") v.precision = PixelPrecision::U16;
    else if (precision == "f16") v.precision = PixelPrecision::F16;
    else if (precision == "f32") v.precision = PixelPrecision::F32;
    else throw InvalidArgument(fmt::format("{}: precision '{}'; expected u8, u16, f16 or f32", where, precision));
    if (const toml::array* bg = (*t)["background"].as_array(); bg && bg->size() == 3)
      v.background = {static_cast<float>((*bg)[0].value_or(0.0)), static_cast<float>((*bg)[1].value_or(0.0)),
                      static_cast<float>((*bg)[2].value_or(0.0)), 1.0f};
    // Clipping: half_spaces = [{normal = [..], point = [..]}], sphere = {centre = [..], inner = r, outer = r},
    // shells = [r0, r1, ...]; radii are fractions of the domain's largest side.
    if (const toml::array* hs = (*t)["half_spaces"].as_array()) {
      for (std::size_t h = 0; h < hs->size(); ++h) {
        const toml::table* ht = (*hs)[h].as_table();
        if (!ht) throw InvalidArgument(fmt::format("{}: half_spaces[{}] is not a table {{normal, point}}", where, h));
        const toml::array* n = (*ht)["normal"].as_array();
        if (!n || n->size() != 3) throw InvalidArgument(fmt::format("{}: half_spaces[{}].normal: expected [x, y, z]", where, h));
        v.halfSpaces.push_back({{(*n)[0].value_or(0.0), (*n)[1].value_or(0.0), (*n)[2].value_or(0.0)},
                                domainPoint(ht->get("point"), domain, fmt::format("{}: half_spaces[{}].point", where, h))});
      }
    }
    if (const toml::table* sphere = (*t)["sphere"].as_table()) {
      v.sphereClip.centre = domainPoint(sphere->get("centre"), domain, where + ": sphere.centre");
      v.sphereClip.innerRadius = (*sphere)["inner"].value_or(0.0) * largest;
      if (const auto outer = (*sphere)["outer"].value<double>()) v.sphereClip.outerRadius = *outer * largest;
    }
    if (const toml::array* shells = (*t)["shells"].as_array())
      for (const auto& r : *shells) v.shellRadii.push_back(r.value_or(0.0) * largest);
    // reconstruction = "trilinear" | "nearest" | "cubic-bspline"; opacity_correction = true;
    // effects = {shading = true, light = [x, y, z] (omit: headlight), depth_cue = 0.5, mip = true, highlight = 0.01}
    const std::string reconstruction = (*t)["reconstruction"].value_or(std::string("trilinear"));
    bool knownReconstruction = false;
    for (Reconstruction r : {Reconstruction::Trilinear, Reconstruction::Nearest, Reconstruction::CubicBSpline})
      if (reconstruction == toString(r)) v.reconstruction = r, knownReconstruction = true;
    if (!knownReconstruction)
      throw InvalidArgument(fmt::format("{}: reconstruction '{}'; expected trilinear, nearest or cubic-bspline", where,
                                        reconstruction));
    v.opacityCorrection = (*t)["opacity_correction"].value_or(true);
    // error = 1e-3 (the budget: each pixel within it of the converged render); integration = "point-sampled" | "pre-integrated"
    v.maxError = (*t)["error"].value_or(0.0);
    const std::string integration = (*t)["integration"].value_or(std::string("point-sampled"));
    if (const auto chosen = integrationFromString(integration)) v.integration = *chosen;
    else
      throw InvalidArgument(fmt::format("{}: integration '{}'; expected point-sampled or pre-integrated", where,
                                        integration));
    if (const toml::table* fx = (*t)["effects"].as_table()) {
      Effects& e = v.effects;
      e.shading = (*fx)["shading"].value_or(false);
      if (const toml::array* light = (*fx)["light"].as_array(); light && light->size() == 3) {
        e.headlight = false;
        e.lightDirection = {(*light)[0].value_or(0.0), (*light)[1].value_or(0.0), (*light)[2].value_or(0.0)};
      }
      e.depthCue = static_cast<float>((*fx)["depth_cue"].value_or(0.0));
      if (e.depthCue > 0) {  // fades across the domain, seen from the eye
        const double d = length(v.camera.eye - 0.5 * (domain.lo + domain.hi));
        e.cueNear = std::max(0.0, d - 0.5 * largest), e.cueFar = d + 0.5 * largest;
      }
      e.maximumIntensity = (*fx)["mip"].value_or(false);
      e.highlightWidth = (*fx)["highlight"].value_or(0.0) * largest;
      for (const auto& [key, value] : *fx)
        if (!std::set<std::string>{"shading", "light", "depth_cue", "mip", "highlight"}.count(std::string(key.str())))
          warn(fmt::format("{}: effects: unknown key '{}' ignored", where, key.str()));
    }
    try {
      validate(v);
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(fmt::format("{}: {}", path.string(), e.what()));
    }
    views.push_back(v);
  }
  return views;
}

}  // namespace kiln::formats
