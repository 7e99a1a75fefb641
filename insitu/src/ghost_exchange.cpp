// SPDX-License-Identifier: Apache-2.0
#include "kiln/insitu/ghost_exchange.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include <fmt/format.h>

#include "kiln/core/error.h"

namespace kiln::insitu {
namespace {

using Index3 = std::array<std::int64_t, 3>;

// Half-open box of global cell (node) indices.
struct IndexBox {
  Index3 lo{0, 0, 0}, hi{0, 0, 0};
  bool empty() const { return !(lo[0] < hi[0] && lo[1] < hi[1] && lo[2] < hi[2]); }
  std::int64_t extent(int a) const { return hi[a] - lo[a]; }
  std::int64_t volume() const { return empty() ? 0 : extent(0) * extent(1) * extent(2); }
};

IndexBox intersect(const IndexBox& a, const IndexBox& b) {
  IndexBox r;
  for (int i = 0; i < 3; ++i) r.lo[i] = std::max(a.lo[i], b.lo[i]), r.hi[i] = std::min(a.hi[i], b.hi[i]);
  return r;
}

IndexBox grown(const IndexBox& box, std::int64_t width) {
  IndexBox r = box;
  for (int i = 0; i < 3; ++i) r.lo[i] -= width, r.hi[i] += width;
  return r;
}

// What each member announces, as int64s.
struct Announcement {
  static constexpr std::size_t kCount = 18;
  bool ok = false;
  std::int64_t width = 0, cellBytes = 0, centering = 0, amrFactor = 0, cellKind = 0;
  IndexBox owned;
  Index3 domain{0, 0, 0};
  std::array<bool, 3> stretched{false, false, false};

  std::vector<std::int64_t> encode() const {
    std::vector<std::int64_t> v{ok, width, cellBytes, centering, amrFactor, cellKind};
    for (int a = 0; a < 3; ++a) v.push_back(owned.lo[a]);
    for (int a = 0; a < 3; ++a) v.push_back(owned.hi[a] - owned.lo[a]);
    for (int a = 0; a < 3; ++a) v.push_back(domain[a]);
    for (int a = 0; a < 3; ++a) v.push_back(stretched[a]);
    return v;
  }
  static Announcement decode(const std::int64_t* v) {
    Announcement m;
    m.ok = v[0] != 0, m.width = v[1], m.cellBytes = v[2], m.centering = v[3], m.amrFactor = v[4], m.cellKind = v[5];
    for (int a = 0; a < 3; ++a) {
      m.owned.lo[a] = v[6 + a];
      m.owned.hi[a] = v[6 + a] + v[9 + a];
      m.domain[a] = v[12 + a];
      m.stretched[a] = v[15 + a] != 0;
    }
    return m;
  }
};

std::int64_t cellBytes(const render::BrickCells& cells) {
  return std::visit(
      [](const auto& c) -> std::int64_t {
        using T = std::decay_t<decltype(c)>;
        if constexpr (std::is_same_v<T, render::Rgb8Cells>) return 3;
        else if constexpr (std::is_same_v<T, render::Rgba8Cells>) return 4;
        else return sizeof(*c.values);
      },
      cells);
}

const std::byte* cellData(const render::BrickCells& cells) {
  return std::visit([](const auto& c) { return reinterpret_cast<const std::byte*>(c.values); }, cells);
}

render::BrickCells pointedAt(render::BrickCells cells, const std::byte* data) {
  std::visit(
      [&](auto& c) { c.values = reinterpret_cast<std::remove_reference_t<decltype(c.values)>>(data); }, cells);
  return cells;
}

// Copies `region` (global indices) between two arrays of cellBytes-sized
// cells, each given by the global index box it holds.
void copyRegion(const IndexBox& region, std::int64_t bytes, const std::byte* from, const IndexBox& fromBox,
                std::byte* to, const IndexBox& toBox) {
  if (region.empty()) return;
  const auto offset = [bytes](const IndexBox& box, std::int64_t x, std::int64_t y, std::int64_t z) {
    return ((((z - box.lo[2]) * box.extent(1)) + (y - box.lo[1])) * box.extent(0) + (x - box.lo[0])) * bytes;
  };
  const auto row = static_cast<std::size_t>(region.extent(0) * bytes);
  for (std::int64_t z = region.lo[2]; z < region.hi[2]; ++z)
    for (std::int64_t y = region.lo[1]; y < region.hi[1]; ++y)
      std::memcpy(to + offset(toBox, region.lo[0], y, z), from + offset(fromBox, region.lo[0], y, z), row);
}

// Beyond the domain, each axis in turn repeats its edge plane (so corners
// take the corner cell).
void clampToDomain(std::byte* data, const IndexBox& box, const IndexBox& domain, std::int64_t bytes) {
  const std::int64_t stride[3] = {bytes, bytes * box.extent(0), bytes * box.extent(0) * box.extent(1)};
  for (int a = 0; a < 3; ++a) {
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    for (std::int64_t i = box.lo[a]; i < box.hi[a]; ++i) {
      if (i >= domain.lo[a] && i < domain.hi[a]) continue;
      const std::int64_t e = i < domain.lo[a] ? domain.lo[a] : domain.hi[a] - 1;
      for (std::int64_t k = 0; k < box.extent(c); ++k)
        for (std::int64_t j = 0; j < box.extent(b); ++j) {
          const std::int64_t rest = j * stride[b] + k * stride[c];
          std::memcpy(data + (i - box.lo[a]) * stride[a] + rest, data + (e - box.lo[a]) * stride[a] + rest,
                      static_cast<std::size_t>(bytes));
        }
    }
  }
}

// Cells no brick owns: NaN for float cells (transparent), 0 otherwise.
void fillHoles(std::vector<std::byte>& data, const render::BrickCells& cells) {
  if (std::holds_alternative<render::Float32Cells>(cells)) {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (std::size_t i = 0; i + sizeof nan <= data.size(); i += sizeof nan) std::memcpy(&data[i], &nan, sizeof nan);
  } else if (std::holds_alternative<render::Float64Cells>(cells)) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (std::size_t i = 0; i + sizeof nan <= data.size(); i += sizeof nan) std::memcpy(&data[i], &nan, sizeof nan);
  }
}

Announcement announce(const render::Brick* owned, int width) {
  Announcement me;
  if (!owned) return me;
  if (width < 1 || width > render::kMaxGhostWidth)
    throw InvalidArgument(fmt::format("brick {}: ghost exchange of width {}; expected 1..{}", owned->id, width,
                                      render::kMaxGhostWidth));
  if (owned->ghostWidth != 0)
    throw InvalidArgument(fmt::format("brick {}: ghost exchange with ghost width {} in the array; expected the owned "
                                      "cells only",
                                      owned->id, owned->ghostWidth));
  if (owned->amrFactor != 1)
    throw InvalidArgument(fmt::format("brick {}: ghost exchange with AMR factor {}; expected 1", owned->id, owned->amrFactor));
  if (!cellData(owned->cells)) throw InvalidArgument(fmt::format("brick {}: cell array is NULL", owned->id));
  me.ok = true;
  me.width = width;
  me.cellBytes = cellBytes(owned->cells);
  me.centering = static_cast<std::int64_t>(owned->centering);
  me.amrFactor = owned->amrFactor;
  me.cellKind = static_cast<std::int64_t>(owned->cells.index());
  for (int a = 0; a < 3; ++a) {
    if (owned->size[a] < 1)
      throw InvalidArgument(fmt::format("brick {}: size {} along axis {}; expected >= 1", owned->id, owned->size[a], a));
    me.owned.lo[a] = owned->cellOrigin[a];
    me.owned.hi[a] = owned->cellOrigin[a] + owned->size[a];
    me.domain[a] = owned->domainCells[a];
    me.stretched[a] = owned->coordinates[a] != nullptr;
  }
  return me;
}

// The domain every member agrees on, or InvalidArgument (thrown on every
// member alike, since all see the same announcements).
IndexBox agreedDomain(const std::vector<Announcement>& all) {
  const Announcement* first = nullptr;
  IndexBox united{{std::numeric_limits<std::int64_t>::max(), std::numeric_limits<std::int64_t>::max(),
                   std::numeric_limits<std::int64_t>::max()},
                  {std::numeric_limits<std::int64_t>::min(), std::numeric_limits<std::int64_t>::min(),
                   std::numeric_limits<std::int64_t>::min()}};
  for (std::size_t m = 0; m < all.size(); ++m) {
    const Announcement& x = all[m];
    if (!x.ok) continue;
    if (!first) first = &x;
    const auto differ = [&](const char* what, std::int64_t mine, std::int64_t theirs) {
      if (mine != theirs)
        throw InvalidArgument(fmt::format("ghost exchange: rank {} has {} {} where rank {} has {}; expected the same on "
                                          "every rank",
                                          m, what, mine, first - all.data(), theirs));
    };
    differ("ghost width", x.width, first->width);
    differ("cell type", x.cellKind, first->cellKind);
    differ("centering", x.centering, first->centering);
    for (int a = 0; a < 3; ++a) {
      differ(a == 0 ? "domain size x" : a == 1 ? "domain size y" : "domain size z", x.domain[a], first->domain[a]);
      differ(a == 0 ? "stretched x" : a == 1 ? "stretched y" : "stretched z", x.stretched[a], first->stretched[a]);
      united.lo[a] = std::min(united.lo[a], x.owned.lo[a]);
      united.hi[a] = std::max(united.hi[a], x.owned.hi[a]);
    }
  }
  if (!first) return {};
  IndexBox domain = united;
  for (int a = 0; a < 3; ++a)
    if (first->domain[a] > 0) domain.lo[a] = 0, domain.hi[a] = first->domain[a];
  for (std::size_t m = 0; m < all.size(); ++m)
    if (all[m].ok)
      for (int a = 0; a < 3; ++a)
        if (all[m].owned.lo[a] < domain.lo[a] || all[m].owned.hi[a] > domain.hi[a])
          throw InvalidArgument(fmt::format("ghost exchange: rank {} owns cells {}..{} along axis {}, outside the domain's "
                                            "0..{}",
                                            m, all[m].owned.lo[a], all[m].owned.hi[a] - 1, a, domain.hi[a] - 1));
  return domain;
}

}  // namespace

std::optional<GhostedBrick> GhostExchange::exchange(const render::Brick* owned, int width) {
  // Refusals of this member's own brick are made collective: it announces
  // itself as not taking part, then reports why.
  std::string refusal;
  Announcement mine;
  try {
    mine = announce(owned, width);
  } catch (const InvalidArgument& e) {
    refusal = e.what();
  }
  const int count = members(), me = member();
  const std::vector<std::int64_t> gathered = allGather(mine.encode());
  std::vector<Announcement> all;
  for (int m = 0; m < count; ++m) all.push_back(Announcement::decode(&gathered[static_cast<std::size_t>(m) * Announcement::kCount]));
  const IndexBox domain = agreedDomain(all);

  // Stretched axes: every member's coordinates, assembled into the global axis.
  const bool cellCentred = mine.ok ? mine.centering == 0 : true;
  std::array<std::vector<double>, 3> axis;
  for (int a = 0; a < 3; ++a) {
    const Announcement* any = nullptr;
    for (const Announcement& x : all) if (x.ok) { any = &x; break; }
    if (!any || !any->stretched[a]) continue;
    const std::int64_t extra = any->centering == 0 ? 1 : 0;  // cell faces: one more than cells
    std::vector<int> counts;
    for (const Announcement& x : all) counts.push_back(x.ok ? static_cast<int>(x.owned.extent(a) + extra) : 0);
    std::vector<double> values;
    if (mine.ok) values.assign(owned->coordinates[a], owned->coordinates[a] + counts[static_cast<std::size_t>(me)]);
    const std::vector<double> pieces = allGatherV(values, counts);
    std::vector<double>& global = axis[static_cast<std::size_t>(a)];
    global.assign(static_cast<std::size_t>(domain.extent(a) + extra), std::numeric_limits<double>::quiet_NaN());
    std::size_t at = 0;
    for (int m = 0; m < count; ++m)
      for (int i = 0; i < counts[static_cast<std::size_t>(m)]; ++i, ++at) {
        double& slot = global[static_cast<std::size_t>(all[static_cast<std::size_t>(m)].owned.lo[a] - domain.lo[a] + i)];
        if (!std::isnan(slot) && slot != pieces[at])
          throw InvalidArgument(fmt::format("ghost exchange: axis {} coordinate {} is {} on rank {} but {} on another; "
                                            "expected the same global coordinates on every rank",
                                            a, all[static_cast<std::size_t>(m)].owned.lo[a] + i, pieces[at], m, slot));
        slot = pieces[at];
      }
    if (global.size() < 2)
      throw InvalidArgument(fmt::format("ghost exchange: axis {} has {} coordinate; expected at least 2", a, global.size()));
    for (std::size_t i = 0; i < global.size(); ++i)
      if (std::isnan(global[i]))
        throw InvalidArgument(fmt::format("ghost exchange: axis {} coordinate {} is given by no rank", a,
                                          domain.lo[a] + static_cast<std::int64_t>(i)));
  }
  // Who sends what to whom: my grown box, inside the domain, from each owner.
  const IndexBox local = grown(mine.owned, mine.width);
  std::vector<std::vector<std::byte>> send(static_cast<std::size_t>(count)), receive(static_cast<std::size_t>(count));
  const std::byte* ownedData = mine.ok ? cellData(owned->cells) : nullptr;
  for (int m = 0; m < count; ++m) {
    const Announcement& them = all[static_cast<std::size_t>(m)];
    if (m == me || !them.ok || !mine.ok) continue;
    const IndexBox wanted = intersect(intersect(local, domain), them.owned);
    receive[static_cast<std::size_t>(m)].resize(static_cast<std::size_t>(wanted.volume() * mine.cellBytes));
    const IndexBox given = intersect(intersect(grown(them.owned, them.width), domain), mine.owned);
    std::vector<std::byte>& out = send[static_cast<std::size_t>(m)];
    out.resize(static_cast<std::size_t>(given.volume() * mine.cellBytes));
    copyRegion(given, mine.cellBytes, ownedData, mine.owned, out.data(), given);
  }
  swap(send, receive);  // point to point; empty buffers are not sent
  if (!refusal.empty()) throw InvalidArgument(refusal);
  if (!mine.ok) return std::nullopt;

  GhostedBrick result;
  result.values.resize(static_cast<std::size_t>(local.volume() * mine.cellBytes));
  fillHoles(result.values, owned->cells);
  copyRegion(mine.owned, mine.cellBytes, ownedData, mine.owned, result.values.data(), local);
  for (int m = 0; m < count; ++m) {
    const Announcement& them = all[static_cast<std::size_t>(m)];
    if (m == me || !them.ok) continue;
    const IndexBox wanted = intersect(intersect(local, domain), them.owned);
    copyRegion(wanted, mine.cellBytes, receive[static_cast<std::size_t>(m)].data(), wanted, result.values.data(), local);
  }
  clampToDomain(result.values.data(), local, domain, mine.cellBytes);

  result.brick = *owned;
  result.brick.ghostWidth = width;
  result.brick.cells = pointedAt(owned->cells, result.values.data());
  for (int a = 0; a < 3; ++a) {
    // The domain as a brick counts it, cells 0 .. N - 1: agreed from the
    // owned boxes when no member knew it, it may start elsewhere, and is
    // then left unknown rather than misstated.
    result.brick.domainCells[a] = domain.lo[a] == 0 ? domain.hi[a] : owned->domainCells[a];
    const std::vector<double>& global = axis[static_cast<std::size_t>(a)];
    if (global.empty()) continue;
    // The ghosted array's faces (nodes): global ones, extrapolated beyond the ends.
    const auto n = static_cast<std::int64_t>(global.size());
    std::vector<double>& c = result.coordinates[static_cast<std::size_t>(a)];
    for (std::int64_t i = local.lo[a]; i < local.hi[a] + (cellCentred ? 1 : 0); ++i) {
      const std::int64_t j = i - domain.lo[a];
      if (j < 0) c.push_back(global[0] - static_cast<double>(-j) * (global[1] - global[0]));
      else if (j >= n) c.push_back(global[n - 1] + static_cast<double>(j - n + 1) * (global[n - 1] - global[n - 2]));
      else c.push_back(global[static_cast<std::size_t>(j)]);
    }
    result.brick.coordinates[a] = c.data();
  }
  return result;
}

namespace {

class SingleBrick final : public GhostExchange {
 protected:
  int members() const override { return 1; }
  int member() const override { return 0; }
  std::vector<std::int64_t> allGather(const std::vector<std::int64_t>& mine) override { return mine; }
  std::vector<double> allGatherV(const std::vector<double>& mine, const std::vector<int>&) override { return mine; }
  void swap(const std::vector<std::vector<std::byte>>&, std::vector<std::vector<std::byte>>&) override {}
};

}  // namespace

std::unique_ptr<GhostExchange> singleBrickGhostExchange() { return std::make_unique<SingleBrick>(); }

}  // namespace kiln::insitu
