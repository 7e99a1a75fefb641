// SPDX-License-Identifier: Apache-2.0
// The contract that makes any split of the grid give the image of one
// brick, for every renderer plugin: along each ray of the view, samples sit
// at t = k * view.step (the same lattice in every brick, since rays are
// bit-identical: CameraRays::throughPixel); a brick takes exactly the
// samples whose position lies in its half-open owned box, decided in double
// on that position; clipping (near/far, half-spaces, sphere, shell layer)
// becomes at most two parameter intervals per ray, the same in every brick.
// So every sample is taken by exactly one brick, and composited in order.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "kiln/core/camera_rays.h"
#include "kiln/core/geometry.h"
#include "kiln/core/view.h"

namespace kiln::render {

// The lattice samples of one ray that one brick takes for one layer: at
// most two runs first[i]..last[i] (inclusive), front to back.
struct SampleRuns {
  int count = 0;
  std::int64_t first[2] = {0, 0}, last[2] = {0, 0};
};

// The samples of a ray inside one brick's owned box, whatever the layer:
// k in [first, last]; empty when the ray takes none.
struct OwnedRange {
  std::int64_t first = 0, last = -1;
  bool empty() const { return first > last; }
};

// `owned` is the brick's world box intersected with the view's clip box.
OwnedRange ownedRange(const Ray& ray, const Box3& owned, double step);
// The runs of one layer within an owned range: what a ray crossing every
// shell of a layered view computes once, then clips per layer.
SampleRuns layerSampleRuns(const Ray& ray, const View& view, std::uint32_t layer, OwnedRange owned);
// The runs of every layer (runs.size() of them) at once, each exactly what
// layerSampleRuns gives. Within a ray a radius two layers share is solved
// once; a ray that starts at the shells' centre (a view from the centre,
// the paper's) meets every sphere at its radius whatever its direction, so
// those spheres and their lattice indices are solved once per view.
class LayeredSampleRuns {
 public:
  explicit LayeredSampleRuns(const View& view);  // keeps a reference to the view
  void operator()(const Ray& ray, const OwnedRange& owned, std::span<SampleRuns> runs) const;
  // One layer's runs, exactly layerSampleRuns's; for a layer clipped by near
  // and far alone (most views) its lattice indices are solved once per view.
  SampleRuns operator()(const Ray& ray, const OwnedRange& owned, std::uint32_t layer) const;

 public:
  // A sphere as a ray from the centre meets it (whatever its direction).
  struct Sphere {
    bool hit = false;
    double enter = 0, exit = 0;
    std::int64_t kEnter = 0, kExit = 0;  // first lattice index at or after each
  };
 private:
  struct Layer {
    double inner, outer;
    Sphere innerFromCentre, outerFromCentre;
    bool nearFarOnly;  // clipped by near and far alone: then its samples are nearFarFirst..nearFarLast
    std::int64_t nearFarFirst, nearFarLast;
  };
  const View* view_;
  std::vector<Layer> layers_;
  // Without half-spaces, a ray from the centre has the same runs in every
  // layer whatever its direction, before they are cut to the brick: solved
  // once per view (empty otherwise).
  std::vector<SampleRuns> centredRuns_;
};

}  // namespace kiln::render
