// SPDX-License-Identifier: Apache-2.0
// What the C API's two libraries share (kiln::capi, and kiln::capi_mpi for
// team sessions): the session handle and the exception firewall.
#pragma once

#include <functional>
#include <memory>
#include <new>
#include <string>

#include <fmt/format.h>

#include "kiln.h"
#include "kiln/core/error.h"
#include "kiln/insitu/session.h"

namespace kiln::capi {

extern thread_local std::string lastError;

// A feature this build lacks (e.g. MPI teams without KILN_WITH_MPI).
class Unsupported : public kiln::Error {
 public:
  using kiln::Error::Error;
};

// Records "function: prefix what" as the last error. Never throws: out of
// memory, kiln_last_error() says that instead.
void recordError(const char* function, const char* prefix, const char* what) noexcept;
// The last error is cleared (a call succeeded).
void clearError() noexcept;

// Runs `body`, mapping what it throws to a kiln_status and lastError
// (prefixed by `function`); nothing escapes, the handlers included.
template <class F>
kiln_status guarded(const char* function, F&& body) noexcept {
  try {
    body();
    clearError();
    return KILN_OK;
  } catch (const InvalidArgument& e) {
    recordError(function, "", e.what());
    return KILN_ERROR_INVALID_ARGUMENT;
  } catch (const IoError& e) {
    recordError(function, "", e.what());
    return KILN_ERROR_IO;
  } catch (const FormatError& e) {
    recordError(function, "", e.what());
    return KILN_ERROR_FORMAT;
  } catch (const Unsupported& e) {
    recordError(function, "", e.what());
    return KILN_ERROR_UNSUPPORTED;
  } catch (const std::bad_alloc&) {
    recordError(function, "", "out of memory");
    return KILN_ERROR_OUT_OF_MEMORY;
  } catch (const std::exception& e) {
    recordError(function, "internal error: ", e.what());
    return KILN_ERROR_INTERNAL;
  } catch (...) {
    recordError(function, "", "internal error (unknown exception)");
    return KILN_ERROR_INTERNAL;
  }
}

}  // namespace kiln::capi

// The C handle: the C++ session, and whether its ghost exchange reaches
// every brick (a team session's communicator, or a single writer).
struct kiln_session {
  kiln_session(std::unique_ptr<kiln::formats::DumpSink> sink, int threads,
               std::shared_ptr<kiln::insitu::GhostExchange> ghosts, bool reachesEveryBrick)
      : session(std::move(sink), kiln::insitu::SessionOptions{.threads = threads, .ghosts = std::move(ghosts)}),
        exchangeReachesEveryBrick(reachesEveryBrick) {}
  kiln::insitu::Session session;
  bool exchangeReachesEveryBrick;

  // One render call: reads the C structs and the cells (`cells` builds them
  // from the call's arguments and may throw), records a refusal as the
  // view's loss (and takes part in the ghost exchange all the same). Throws.
  void render(const kiln_view* v, const kiln_brick* b, const std::function<kiln::render::BrickCells()>& cells);
};
