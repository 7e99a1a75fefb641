// SPDX-License-Identifier: Apache-2.0
#include "kiln/insitu/session.h"

#include <cstdio>

#include <sched.h>

#include <fmt/format.h>

#include "kiln/core/error.h"

namespace kiln::insitu {

int availableCores() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) != 0) return 1;
  return std::max(1, CPU_COUNT(&set));
}

Session::Session(std::unique_ptr<formats::DumpSink> sink, SessionOptions options)
    : sink_(std::move(sink)), options_(std::move(options)) {
  if (!sink_) throw InvalidArgument("session: no dump sink");
  if (options_.threads < 0) throw InvalidArgument(fmt::format("session: threads {}; expected >= 0", options_.threads));
  if (!options_.log) options_.log = [](const std::string& line) { std::fprintf(stderr, "kiln: %s\n", line.c_str()); };
  threads_ = options_.threads > 0 ? options_.threads : availableCores();
  if (!options_.ghosts) options_.ghosts = singleBrickGhostExchange();
}

Session::~Session() {
  const formats::WriteStatus s = close();
  if (!s.ok()) options_.log(s.error);
}

std::optional<std::uint64_t> Session::dumpNumber() const {
  if (!inDump_) return std::nullopt;
  return step_.header.dumpNumber;
}

void Session::beginDump(std::uint64_t dump) {
  if (closed_) throw InvalidArgument("session is closed");
  if (inDump_)
    throw InvalidArgument(fmt::format("dump {} is still open; end it before dump {}", step_.header.dumpNumber, dump));
  step_ = {};
  step_.header.dumpNumber = dump;
  failedViews_.clear();
  inDump_ = true;
}

const render::Renderer& Session::rendererFor(const View& view) {
  auto it = renderers_.find(view.renderer);
  if (it == renderers_.end()) {
    try {
      it = renderers_.emplace(view.renderer, render::createRenderer(view.renderer)).first;
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(fmt::format("view {} '{}': {}", view.id, view.name, e.what()));
    }
  }
  return *it->second;
}

void Session::render(const View& view, const render::Brick& brick) {
  if (!inDump_) throw InvalidArgument("no dump step is open; begin one first");
  try {
    validate(view);
    const View* stored = nullptr;
    for (const View& seen : step_.views)
      if (seen.id == view.id) {
        if (!(seen == view))
          throw InvalidArgument(fmt::format("view {} '{}' differs from the view {} '{}' of an earlier call in dump {}",
                                            view.id, view.name, seen.id, seen.name, step_.header.dumpNumber));
        stored = &seen;
      }
    render::RenderStats call;
    std::vector<PartialPlane> partials =
        rendererFor(view).renderLayers(brick, view, {threads_, &call});
    if (!stored) step_.views.push_back(view);
    for (PartialPlane& p : partials) step_.partials.push_back(std::move(p));
    stats_.samplesTaken += call.samplesTaken;
    stats_.nonFinitePixels += call.nonFinitePixels;
    stats_.kernel = call.kernel;
    if (call.nonFinitePixels > 0 && !reportedNonFinite_) {
      reportedNonFinite_ = true;
      options_.log(fmt::format("dump {} view {} '{}' brick {}: the renderer made {} non-finite or out-of-range pixels; "
                               "they are transparent (reported once per session)",
                               step_.header.dumpNumber, view.id, view.name, brick.id, call.nonFinitePixels));
    }
  } catch (const std::exception& e) {
    failedViews_.emplace(view.id, fmt::format("brick {}: {}", brick.id, e.what()));
    throw;
  }
}

void Session::renderExchangingGhosts(const View& view, const render::Brick& owned, int ghostWidth) {
  std::optional<GhostedBrick> ghosted;
  try {
    // Take part even when refusing, so the other members do not wait.
    ghosted = options_.ghosts->exchange(inDump_ ? &owned : nullptr, ghostWidth);
    if (!inDump_) throw InvalidArgument("no dump step is open; begin one first");
  } catch (const std::exception& e) {
    if (inDump_) failedViews_.emplace(view.id, fmt::format("brick {}: {}", owned.id, e.what()));
    throw;
  }
  render(view, ghosted->brick);
}

void Session::refuse(std::uint32_t viewId, const std::string& reason, int ghostWidth) {
  if (ghostWidth > 0) {
    try {
      options_.ghosts->exchange(nullptr, ghostWidth);
    } catch (const std::exception&) {
      // The members' bricks did not fit together; this call is refused anyway.
    }
  }
  if (inDump_) failedViews_.emplace(viewId, reason);
}

formats::WriteStatus Session::endDump() {
  if (closed_) return {"session is closed; nothing was handed over"};
  if (!inDump_) {
    // Take part anyway: a team member that skipped the begin must not leave
    // the others waiting in the step's collectives.
    const std::uint64_t dump = lastDump_ ? *lastDump_ + 1 : 0;
    const std::string reason = fmt::format("dump {}: the step was ended without being begun", dump);
    formats::WriteStatus s = sink_->submitFailure(dump, reason);
    return {s.ok() ? reason : reason + "; " + s.error};
  }
  inDump_ = false;
  lastDump_ = step_.header.dumpNumber;
  if (!failedViews_.empty()) {
    formats::TeamStatus losses;
    for (const auto& [viewId, reason] : failedViews_) losses.missing.push_back({0, viewId, reason});
    step_.team = std::move(losses);
  }
  formats::WriteStatus s = sink_->submit(std::move(step_));
  step_ = {};
  failedViews_.clear();
  return s;
}

formats::WriteStatus Session::flush() { return sink_->flush(); }

formats::WriteStatus Session::close() {
  if (closed_) return {};
  closed_ = true;
  return sink_->close();
}

}  // namespace kiln::insitu
