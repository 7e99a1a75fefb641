// SPDX-License-Identifier: Apache-2.0
#include "kiln/finish/sphere.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "kiln/core/camera_rays.h"
#include "kiln/core/error.h"

namespace kiln::finish {
namespace {

// Views that differ only in projection, size, id and name see the same scene.
bool sameScene(const View& a, const View& b) {
  View x = a, y = b;
  for (View* v : {&x, &y}) {
    v->camera.projection = Projection::LonLat;
    v->width = v->height = 1;
    v->id = 0;
    v->name.clear();
    v->outputPattern.clear();
  }
  return x == y;
}

std::string commonPrefix(const std::vector<std::string>& names) {
  std::string prefix = names.front();
  for (const std::string& n : names) {
    std::size_t k = 0;
    while (k < prefix.size() && k < n.size() && prefix[k] == n[k]) ++k;
    prefix.resize(k);
  }
  return prefix;
}

// Bilinear on premultiplied pixels at continuous pixel coordinates.
PremultipliedRgba sampleBilinear(const RgbaImage& image, double px, double py, bool wrapX) {
  const double u = px - 0.5, v = py - 0.5;
  const int x0 = static_cast<int>(std::floor(u)), y0 = static_cast<int>(std::floor(v));
  const float fx = static_cast<float>(u - x0), fy = static_cast<float>(v - y0);
  const auto fetch = [&](int x, int y) {
    if (wrapX) x = ((x % image.width) + image.width) % image.width;
    else x = std::clamp(x, 0, image.width - 1);
    y = std::clamp(y, 0, image.height - 1);
    return image.at(x, y);
  };
  const PremultipliedRgba a = fetch(x0, y0), b = fetch(x0 + 1, y0), c = fetch(x0, y0 + 1), d = fetch(x0 + 1, y0 + 1);
  const auto mix = [&](float p, float q, float r, float s) {
    return (1 - fy) * ((1 - fx) * p + fx * q) + fy * ((1 - fx) * r + fx * s);
  };
  return {mix(a.r, b.r, c.r, d.r), mix(a.g, b.g, c.g, d.g), mix(a.b, b.b, c.b, d.b), mix(a.a, b.a, c.a, d.a)};
}

void checkSize(const View& view, const RgbaImage& image) {
  if (image.width != view.width || image.height != view.height)
    throw InvalidArgument(fmt::format("view {} '{}': image is {}x{}; expected {}x{}", view.id, view.name, image.width,
                                      image.height, view.width, view.height));
}

}  // namespace

std::vector<SphereGroup> findSphereGroups(const std::map<std::uint32_t, View>& views) {
  std::vector<SphereGroup> groups;
  std::vector<std::uint32_t> used;
  const auto isUsed = [&](std::uint32_t id) { return std::find(used.begin(), used.end(), id) != used.end(); };
  for (const auto& [bandId, band] : views) {
    if (band.camera.projection != Projection::LonLat || isUsed(bandId)) continue;
    const auto partner = [&](Projection p) -> const View* {
      for (const auto& [id, v] : views)
        if (v.camera.projection == p && !isUsed(id) && v.width == v.height && sameScene(band, v)) return &v;
      return nullptr;
    };
    const View* north = partner(Projection::NorthPole);
    const View* south = partner(Projection::SouthPole);
    if (!north || !south) continue;
    SphereGroup g{bandId, north->id, south->id, band};
    g.sphere.camera.projection = Projection::Sphere;
    g.sphere.width = band.width;
    g.sphere.height = std::max(1, band.width / 2);
    g.sphere.name = commonPrefix({band.name, north->name, south->name}) + "sphere";
    used.insert(used.end(), {bandId, north->id, south->id});
    groups.push_back(std::move(g));
  }
  return groups;
}

RgbaImage assembleSphere(const View& band, const RgbaImage& bandImage, const View& north, const RgbaImage& northImage,
                         const View& south, const RgbaImage& southImage, int width) {
  checkSize(band, bandImage), checkSize(north, northImage), checkSize(south, southImage);
  if (width < 2) throw InvalidArgument(fmt::format("sphere width {}; expected at least 2 pixels", width));
  View sphere = band;
  sphere.camera.projection = Projection::Sphere;
  sphere.width = width;
  sphere.height = std::max(1, width / 2);
  const CameraRays sphereRays(sphere), bandRays(band), northRays(north), southRays(south);
  RgbaImage out(sphere.width, sphere.height);
#pragma omp parallel for schedule(static)
  for (int y = 0; y < sphere.height; ++y)
    for (int x = 0; x < sphere.width; ++x) {
      const Vec3 d = sphereRays.throughPixel(x, y).direction;
      const double latitude = 90.0 - 180.0 * (y + 0.5) / sphere.height;
      double px = 0, py = 0;
      if (std::abs(latitude) <= 45.0) {
        // Rows beyond the band's outermost pixel centres clamp to them.
        const double lon = std::atan2(dot(d, bandRays.east90()), dot(d, bandRays.east0()));
        px = 0.5 * (lon / std::numbers::pi + 1.0) * band.width;
        py = 0.5 * (1.0 - latitude / 45.0) * band.height;
        out.at(x, y) = sampleBilinear(bandImage, px, py, true);
      } else if (latitude > 0) {
        northRays.pixelOfDirection(d, px, py);
        out.at(x, y) = sampleBilinear(northImage, px, py, false);
      } else {
        southRays.pixelOfDirection(d, px, py);
        out.at(x, y) = sampleBilinear(southImage, px, py, false);
      }
    }
  return out;
}

}  // namespace kiln::finish
