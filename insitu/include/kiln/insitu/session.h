// SPDX-License-Identifier: Apache-2.0
// The in-situ session: what a solver rank keeps between dump steps. Each
// render call renders the caller's brick for the call's view (every layer,
// the brick prepared once) with a renderer cached by name; the step's
// partials go to the session's sink at the end of the step: a background
// file writer, or an MPI team's writer. The C and Fortran APIs wrap it one
// call for one call; the demo, `kiln render` and the benchmarks use it too.
//
// Nothing is lost silently: a refused render call (bad view, brick or
// cells) leaves the session going, and the step's file records that this
// writer's partials of that view are missing and why, so the finish job
// fails that view's image and names the cause. Never stalls a team: an end
// without a begin is still handed to the sink, so team members always meet
// in the step's collectives.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "kiln/core/view.h"
#include "kiln/formats/dump_sink.h"
#include "kiln/insitu/ghost_exchange.h"
#include "kiln/render/renderer.h"

namespace kiln::insitu {

struct SessionOptions {
  // Render threads per call; 0: the cores this process may run on (its CPU
  // affinity), so ranks bound to cores by mpirun or srun do not oversubscribe.
  int threads = 0;
  // Where notices go (non-finite pixels, once per session); default: stderr.
  std::function<void(const std::string&)> log = {};
  // Fills the ghost layers of renderExchangingGhosts(); default: one brick
  // alone (clamped at its faces). A team's is mpiGhostExchange(comm).
  std::shared_ptr<GhostExchange> ghosts = {};
};

class Session {
 public:
  Session(std::unique_ptr<formats::DumpSink> sink, SessionOptions options = {});
  ~Session();  // close(); a failure is logged
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  // Opens step `dump`. Throws InvalidArgument while another step is open.
  void beginDump(std::uint64_t dump);
  // Renders every layer of `view` for `brick` into the open step. Every call
  // of a step naming one view id must carry the same view. Throws
  // InvalidArgument naming the view or brick; the view is then recorded as
  // missing this writer's partials in the step's file.
  void render(const View& view, const render::Brick& brick);
  // As render(), for a brick whose array holds only its owned cells (ghost
  // width 0): its `ghostWidth` ghost layers come first from the options'
  // ghost exchange. Collective over the exchange's members: every member
  // makes the same calls in the same order, refused ones included.
  void renderExchangingGhosts(const View& view, const render::Brick& owned, int ghostWidth);
  // A render call refused before it reached the session (its view or brick
  // could not be read): recorded as the view's loss, like the session's own
  // refusals; with ghostWidth > 0 it also takes part in the exchange.
  void refuse(std::uint32_t viewId, const std::string& reason, int ghostWidth = 0);
  // Hands the step to the sink (a team: collective) and returns the sink's
  // status. An end without a begin hands over a failed step and returns why.
  formats::WriteStatus endDump();
  formats::WriteStatus flush();
  formats::WriteStatus close();

  bool inDump() const { return inDump_; }
  std::optional<std::uint64_t> dumpNumber() const;
  int threads() const { return threads_; }
  // Added to by every render call.
  const render::RenderStats& stats() const { return stats_; }

 private:
  const render::Renderer& rendererFor(const View& view);  // its renderer; an unknown one is named with the view

  std::unique_ptr<formats::DumpSink> sink_;
  SessionOptions options_;
  int threads_ = 1;
  bool inDump_ = false;
  bool closed_ = false;
  std::optional<std::uint64_t> lastDump_;
  formats::DumpContents step_;
  std::map<std::uint32_t, std::string> failedViews_;  // view id -> the first refused call's reason
  std::map<std::string, std::unique_ptr<render::Renderer>, std::less<>> renderers_;
  render::RenderStats stats_;
  bool reportedNonFinite_ = false;
};

// The cores this process may run on (sched_getaffinity), at least 1.
int availableCores();

}  // namespace kiln::insitu
