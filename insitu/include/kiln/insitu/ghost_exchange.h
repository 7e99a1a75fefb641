// SPDX-License-Identifier: Apache-2.0
// Ghost layers for solvers that have none. A rank hands over only the cells
// it owns; the exchange gives it back a brick with `width` ghost layers on
// every side: the neighbours' cells where a neighbouring brick owns them
// (neighbours found from the brick boxes every member announces), the edge
// cells repeated (clamped) beyond the domain, NaN (0 for byte cells) in a
// hole no brick covers. Stretched axes get their ghost coordinates the same
// way, extrapolated with the edge spacing beyond the domain.
//
// The algorithm is here once; a transport (one brick in this process, or an
// MPI communicator: mpi_ghost_exchange.h) only moves the bytes. Every
// member calls exchange() once per render call, in the same order: it is
// collective, and a member whose call was refused still takes part (owned =
// nullptr), so nobody waits for it.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "kiln/render/brick.h"

namespace kiln::insitu {

// A brick with ghost layers and the storage its pointers refer to.
struct GhostedBrick {
  render::Brick brick;
  std::vector<std::byte> values;
  std::array<std::vector<double>, 3> coordinates;
};

class GhostExchange {
 public:
  virtual ~GhostExchange() = default;

  // `owned`: a brick with ghostWidth 0 whose array holds its owned cells;
  // nullptr for a member taking part after its call was refused. Throws
  // InvalidArgument, on every member alike, when the members' bricks do not
  // fit together (different widths, cell types, centering, AMR factors).
  std::optional<GhostedBrick> exchange(const render::Brick* owned, int width);

 protected:
  virtual int members() const = 0;
  virtual int member() const = 0;
  // Every member's `mine` (all the same length), concatenated in member order.
  virtual std::vector<std::int64_t> allGather(const std::vector<std::int64_t>& mine) = 0;
  // Every member's values, concatenated; counts[m] values come from member m.
  virtual std::vector<double> allGatherV(const std::vector<double>& mine, const std::vector<int>& counts) = 0;
  // Sends send[m] to member m and receives receive[m] (sized by the caller) from it.
  virtual void swap(const std::vector<std::vector<std::byte>>& send, std::vector<std::vector<std::byte>>& receive) = 0;
};

// One brick, alone in this process: ghosts by clamping at its faces.
std::unique_ptr<GhostExchange> singleBrickGhostExchange();

}  // namespace kiln::insitu
