// SPDX-License-Identifier: Apache-2.0
#include "kiln/formats/views_file.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <optional>
#include <initializer_list>
#include <sstream>
#include <string_view>
#include <type_traits>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "kiln/core/error.h"

namespace kiln::formats {
namespace fs = std::filesystem;
namespace {

const std::initializer_list<std::string_view> kViewKeys{
    "name",       "projection", "eye",    "look_at", "up",     "fov",            "height_fraction",
    "width",      "height",     "step",   "precision", "background", "near",   "half_spaces",
    "sphere",     "shells",     "output", "reconstruction", "opacity_correction", "integration", "error",
    "effects"};

std::string asToml(const toml::node& node) {
  std::ostringstream text;
  node.visit([&](const auto& value) { text << value; });
  return text.str();
}

// A node's value as T, only from TOML's own type for it (a number from an
// integer or a float; toml++'s value<T> also turns integers into booleans).
template <class T>
std::optional<T> strictly(const toml::node& node) {
  if constexpr (std::is_same_v<T, bool>) return node.is_boolean() ? node.value<bool>() : std::nullopt;
  else if constexpr (std::is_same_v<T, std::string>) return node.is_string() ? node.value<std::string>() : std::nullopt;
  else if constexpr (std::is_integral_v<T>) return node.is_integer() ? node.value<T>() : std::nullopt;
  else return node.is_number() ? node.value<T>() : std::nullopt;
}

// A key's value where present, of the type asked for; present with another
// type is an error naming it, never the default in silence.
template <class T>
T valueOr(const toml::table& t, std::string_view key, T fallback, const std::string& where, const char* expected) {
  const toml::node* node = t.get(key);
  if (!node) return fallback;
  if (const std::optional<T> v = strictly<T>(*node)) return *v;
  throw InvalidArgument(fmt::format("{}: {} = {}; expected {}", where, key, asToml(*node), expected));
}
double number(const toml::table& t, std::string_view key, double fallback, const std::string& where) {
  return valueOr<double>(t, key, fallback, where, "a number");
}
std::string text(const toml::table& t, std::string_view key, std::string fallback, const std::string& where) {
  return valueOr<std::string>(t, key, std::move(fallback), where, "a string in quotes");
}
bool flag(const toml::table& t, std::string_view key, bool fallback, const std::string& where) {
  return valueOr<bool>(t, key, fallback, where, "true or false");
}

// [x, y, z] of numbers where the key is present.
std::optional<Vec3> triple(const toml::table& t, std::string_view key, const std::string& where) {
  const toml::node* node = t.get(key);
  if (!node) return std::nullopt;
  const toml::array* a = node->as_array();
  Vec3 v;
  for (int i = 0; a && a->size() == 3 && i < 3; ++i) {
    const std::optional<double> x = strictly<double>((*a)[static_cast<std::size_t>(i)]);
    if (!x) break;
    v[i] = *x;
    if (i == 2) return v;
  }
  throw InvalidArgument(fmt::format("{}: {} = {}; expected three numbers [x, y, z]", where, key, asToml(*node)));
}

Vec3 domainPoint(const toml::node* node, const Box3& d, const std::string& where) {
  const toml::array* a = node ? node->as_array() : nullptr;
  if (!a || a->size() != 3) throw InvalidArgument(fmt::format("{}: expected [x, y, z] (fractions of the domain)", where));
  Vec3 f;
  for (int i = 0; i < 3; ++i) {
    const std::optional<double> v = strictly<double>((*a)[static_cast<std::size_t>(i)]);
    if (!v) throw InvalidArgument(fmt::format("{}: element {} is not a number", where, i));
    f[i] = d.lo[i] + *v * (d.hi[i] - d.lo[i]);
  }
  return f;
}

// Keys a table may hold; any other is reported (a typo would otherwise be
// ignored in silence) and the rest of the table is still read.
void warnUnknownKeys(const toml::table& t, std::initializer_list<std::string_view> known, const std::string& where,
                     const std::function<void(const std::string&)>& warn) {
  for (const auto& [key, value] : t)
    if (std::find(known.begin(), known.end(), key.str()) == known.end())
      warn(fmt::format("{}: unknown key '{}' ignored", where, key.str()));
}

// A key that must hold a table or an array where present: another type is
// an error naming it, never the same as the key being absent.
template <class T>
const T* shaped(const toml::table& t, std::string_view key, const std::string& where, const char* expected) {
  const toml::node* node = t.get(key);
  if (!node) return nullptr;
  if (const T* v = node->as<T>()) return v;
  throw InvalidArgument(fmt::format("{}: {} = {}; expected {}", where, key, asToml(*node), expected));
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
  // The frame the file's fractions and cell steps are read in.
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(domain.lo[a]) || !std::isfinite(domain.hi[a]) || !(domain.lo[a] < domain.hi[a]))
      throw InvalidArgument(fmt::format("{}: domain along axis {} is [{}, {}]; expected finite low < high",
                                        path.string(), a, domain.lo[a], domain.hi[a]));
  if (!(cell > 0) || !std::isfinite(cell))
    throw InvalidArgument(fmt::format("{}: cell size {}; expected a positive finite length", path.string(), cell));
  if (std::FILE* f = std::fopen(path.c_str(), "rb")) {
    std::fclose(f);
  } else {
    throw IoError(fmt::format("{}: cannot open views file: {}", path.string(), std::strerror(errno)));
  }
  toml::table doc;
  try {
    doc = toml::parse_file(path.string());
  } catch (const toml::parse_error& e) {
    throw InvalidArgument(fmt::format("{}:{}: {}", path.string(), e.source().begin.line, e.description()));
  }
  const toml::array* list = doc["view"].as_array();
  if (!list || list->empty()) throw InvalidArgument(fmt::format("{}: no [[view]] tables", path.string()));
  warnUnknownKeys(doc, {"view"}, path.string(), warn);
  std::vector<View> views;
  for (std::size_t i = 0; i < list->size(); ++i) {
    const toml::table* t = (*list)[i].as_table();
    if (!t) throw InvalidArgument(fmt::format("{}: view {} is not a table", path.string(), i));
    View v = obliqueView(domain, cell, defaultWidth, defaultHeight);
    v.id = static_cast<std::uint32_t>(i);
    v.name = text(*t, "name", fmt::format("view{}", i), fmt::format("{}: view {}", path.string(), i));
    const std::string where = fmt::format("{}: view {} '{}'", path.string(), i, v.name);
    warnUnknownKeys(*t, kViewKeys, where, warn);
    for (std::size_t j = 0; j < views.size(); ++j)
      if (views[j].name == v.name)
        throw InvalidArgument(fmt::format("{}: views {} and {} are both named '{}'; expected names that differ (a "
                                          "view's name names its images)", path.string(), j, i, v.name));
    const std::string projection = text(*t, "projection", "perspective", where);
    const std::optional<Projection> parsed = projectionFromString(projection);
    if (!parsed)
      throw InvalidArgument(fmt::format("{}: projection '{}'; expected {}", where, projection, projectionNames()));
    v.camera.projection = *parsed;
    v.outputPattern = text(*t, "output", "", where);
    if (t->contains("eye")) v.camera.eye = domainPoint(t->get("eye"), domain, where + ": eye");
    if (t->contains("look_at")) v.camera.lookAt = domainPoint(t->get("look_at"), domain, where + ": look_at");
    if (const std::optional<Vec3> up = triple(*t, "up", where)) v.camera.up = *up;
    v.camera.verticalFovDegrees = number(*t, "fov", v.camera.verticalFovDegrees, where);
    const double largest = std::max({domain.hi.x - domain.lo.x, domain.hi.y - domain.lo.y, domain.hi.z - domain.lo.z});
    v.camera.orthoHeight = number(*t, "height_fraction", 1.2, where) * largest;
    const auto side = [&](std::string_view key, int fallback) {
      const std::int64_t n = valueOr<std::int64_t>(*t, key, fallback, where, "a whole number of pixels");
      if (n < 1 || n > kMaxImageSide)
        throw InvalidArgument(fmt::format("{}: {} = {}; expected 1..{} pixels", where, key, n, kMaxImageSide));
      return static_cast<int>(n);
    };
    v.width = side("width", defaultWidth);
    v.height = side("height", defaultHeight);
    v.step = number(*t, "step", 0.5, where) * cell;
    v.nearDistance = number(*t, "near", 0.0, where);
    const std::string precision = text(*t, "precision", "f16", where);
    if (precision == "u8") v.precision = PixelPrecision::U8;
    else if (precision == "u16") v.precision = PixelPrecision::U16;
    else if (precision == "f16") v.precision = PixelPrecision::F16;
    else if (precision == "f32") v.precision = PixelPrecision::F32;
    else throw InvalidArgument(fmt::format("{}: precision '{}'; expected u8, u16, f16 or f32", where, precision));
    if (const std::optional<Vec3> bg = triple(*t, "background", where))
      v.background = {static_cast<float>(bg->x), static_cast<float>(bg->y), static_cast<float>(bg->z), 1.0f};
    // Clipping: half_spaces = [{normal = [..], point = [..]}], sphere = {centre = [..], inner = r, outer = r},
    // shells = [r0, r1, ...]; radii are fractions of the domain's largest side.
    if (const toml::array* hs = shaped<toml::array>(*t, "half_spaces", where, "an array [{normal, point}, ...]")) {
      for (std::size_t h = 0; h < hs->size(); ++h) {
        const toml::table* ht = (*hs)[h].as_table();
        if (!ht) throw InvalidArgument(fmt::format("{}: half_spaces[{}] is not a table {{normal, point}}", where, h));
        const std::string at = fmt::format("{}: half_spaces[{}]", where, h);
        warnUnknownKeys(*ht, {"normal", "point"}, at, warn);
        const std::optional<Vec3> normal = triple(*ht, "normal", at);
        if (!normal) throw InvalidArgument(fmt::format("{}: no normal; expected normal = [x, y, z]", at));
        v.halfSpaces.push_back({*normal, domainPoint(ht->get("point"), domain, at + ".point")});
      }
    }
    if (const toml::table* sphere = shaped<toml::table>(*t, "sphere", where, "a table {centre, inner, outer}")) {
      warnUnknownKeys(*sphere, {"centre", "inner", "outer"}, where + ": sphere", warn);
      v.sphereClip.centre = domainPoint(sphere->get("centre"), domain, where + ": sphere.centre");
      v.sphereClip.innerRadius = number(*sphere, "inner", 0.0, where + ": sphere") * largest;
      if (sphere->contains("outer")) v.sphereClip.outerRadius = number(*sphere, "outer", 0.0, where + ": sphere") * largest;
    }
    if (const toml::node* shells = t->get("shells")) {
      const toml::array* radii = shells->as_array();
      for (std::size_t k = 0; radii && k < radii->size(); ++k) {
        const std::optional<double> r = strictly<double>((*radii)[k]);
        if (!r) radii = nullptr;
        else v.shellRadii.push_back(*r * largest);
      }
      if (!radii)
        throw InvalidArgument(fmt::format("{}: shells = {}; expected radii [r0, r1, ...] as numbers", where, asToml(*shells)));
    }
    // reconstruction = "trilinear" | "nearest" | "cubic-bspline"; opacity_correction = true;
    // effects = {shading = true, light = [x, y, z] (omit: headlight), depth_cue = 0.5, mip = true, highlight = 0.01}
    const std::string reconstruction = text(*t, "reconstruction", "trilinear", where);
    bool knownReconstruction = false;
    for (Reconstruction r : {Reconstruction::Trilinear, Reconstruction::Nearest, Reconstruction::CubicBSpline})
      if (reconstruction == toString(r)) v.reconstruction = r, knownReconstruction = true;
    if (!knownReconstruction)
      throw InvalidArgument(fmt::format("{}: reconstruction '{}'; expected trilinear, nearest or cubic-bspline", where,
                                        reconstruction));
    v.opacityCorrection = flag(*t, "opacity_correction", true, where);
    // error = 1e-3 (the budget: each pixel within it of the converged render); integration = "point-sampled" | "pre-integrated"
    v.maxError = number(*t, "error", 0.0, where);
    const std::string integration = text(*t, "integration", "point-sampled", where);
    if (const auto chosen = integrationFromString(integration)) v.integration = *chosen;
    else
      throw InvalidArgument(fmt::format("{}: integration '{}'; expected point-sampled or pre-integrated", where,
                                        integration));
    if (const toml::table* fx = shaped<toml::table>(*t, "effects", where, "a table {shading = true, ...}")) {
      Effects& e = v.effects;
      const std::string at = where + ": effects";
      e.shading = flag(*fx, "shading", false, at);
      if (const std::optional<Vec3> light = triple(*fx, "light", at)) {
        e.headlight = false;
        e.lightDirection = *light;
      }
      e.depthCue = static_cast<float>(number(*fx, "depth_cue", 0.0, at));
      if (e.depthCue > 0) {  // fades across the domain, seen from the eye
        const double d = length(v.camera.eye - 0.5 * (domain.lo + domain.hi));
        e.cueNear = std::max(0.0, d - 0.5 * largest), e.cueFar = d + 0.5 * largest;
      }
      e.maximumIntensity = flag(*fx, "mip", false, at);
      e.highlightWidth = number(*fx, "highlight", 0.0, at) * largest;
      warnUnknownKeys(*fx, {"shading", "light", "depth_cue", "mip", "highlight"}, at, warn);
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
