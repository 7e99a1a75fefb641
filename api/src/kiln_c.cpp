// SPDX-License-Identifier: Apache-2.0
// The C API: converts C structs to kiln types and back, and is the exception
// firewall. Every entry point runs inside guarded() (c_session.h), which
// maps exceptions to a kiln_status and a thread-local message; nothing
// escapes to the caller. Team sessions are in kiln_team_c.cpp (kiln::mpi).
#include "kiln.h"

#include <array>
#include <algorithm>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <functional>
#include <optional>
#include <map>
#include <memory>
#include <new>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "kiln/core/error.h"
#include "kiln/formats/dump_folder.h"
#include "kiln/formats/dump_writer.h"
#include "kiln/formats/views_file.h"
#include "kiln/insitu/session.h"
#include "c_session.h"

namespace {

using namespace kiln;
using kiln::capi::guarded;
using kiln::capi::lastError;
using kiln::capi::recordError;
using kiln::capi::Unsupported;


std::string fixedString(const char* text, std::size_t capacity) { return std::string(text, strnlen(text, capacity)); }

// The struct sizes a kiln.h has had (API 2, the first with struct_size,
// then each version that appended fields): a caller's struct_size must be
// one of them, so a wrong count is refused instead of copying part of a
// field. API 2's kiln_view ended before API 3's `integration`; kiln_brick
// has not grown since API 2.
constexpr std::size_t roundedUp(std::size_t bytes, std::size_t alignment) {
  return (bytes + alignment - 1) / alignment * alignment;
}
// API 3 first had `integration` alone (c967c6f), then `max_error` too.
constexpr std::array<std::size_t, 3> kViewSizes = {roundedUp(offsetof(kiln_view, integration), alignof(kiln_view)),
                                                   roundedUp(offsetof(kiln_view, max_error), alignof(kiln_view)),
                                                   sizeof(kiln_view)};
constexpr std::array<std::size_t, 1> kBrickSizes = {sizeof(kiln_brick)};

template <std::size_t N>
bool published(std::size_t size, const std::array<std::size_t, N>& sizes) {
  return std::find(sizes.begin(), sizes.end(), size) != sizes.end();
}

template <class T, std::size_t N>
T completed(const T& given, const std::array<std::size_t, N>& sizes, const char* what, void (*defaults)(T*, std::size_t)) {
  const std::size_t size = given.struct_size;
  if (size > sizeof(T))
    throw Unsupported(fmt::format("{} of {} bytes, from a kiln.h newer than this library's (API {}, {} bytes); "
                                  "link the kiln the program was compiled against",
                                  what, size, KILN_API_VERSION, sizeof(T)));
  if (!published(size, sizes))
    throw InvalidArgument(fmt::format("{} struct_size is {}; expected the size of a kiln.h's struct, {} (set by "
                                      "{}_defaults())",
                                      what, size, fmt::join(sizes, " or "), what));
  T full;
  defaults(&full, sizeof full);
  std::memcpy(&full, &given, size);
  return full;
}

bool flag(std::int32_t value, const char* field, std::uint32_t id, const std::string& name) {
  if (value != 0 && value != 1)
    throw InvalidArgument(fmt::format("view {} '{}': {} is {}; expected 0 or 1", id, name, field, value));
  return value == 1;
}

Vec3 vec(const double (&v)[3]) { return {v[0], v[1], v[2]}; }
void put(double (&out)[3], Vec3 v) { out[0] = v.x, out[1] = v.y, out[2] = v.z; }

View toView(const kiln_view& given) {
  const kiln_view v = completed(given, kViewSizes, "kiln_view", kiln_view_defaults_sized);
  View view;
  view.id = v.id;
  view.name = fixedString(v.name, sizeof v.name);
  view.renderer = fixedString(v.renderer, sizeof v.renderer);
  view.outputPattern = fixedString(v.output_pattern, sizeof v.output_pattern);
  const auto range = [&](std::int32_t value, const char* field, int lo, int hi, const char* names) {
    if (value < lo || value > hi)
      throw InvalidArgument(fmt::format("view {} '{}': {} {}; expected {} ({}..{})", v.id, view.name, field, value,
                                        names, lo, hi));
    return value;
  };
  range(v.projection, "projection", KILN_PERSPECTIVE, KILN_SPHERE, "KILN_PERSPECTIVE .. KILN_SPHERE");
  range(v.half_space_count, "half_space_count", 0, KILN_MAX_HALF_SPACES, "a count");
  range(v.shell_count, "shell_count", 0, KILN_MAX_SHELL_RADII, "a count");
  range(v.precision, "precision", KILN_PRECISION_U8, KILN_PRECISION_F32, "KILN_PRECISION_U8 .. F32");
  range(v.reconstruction, "reconstruction", KILN_TRILINEAR, KILN_CUBIC_BSPLINE, "KILN_TRILINEAR .. KILN_CUBIC_BSPLINE");
  range(v.integration, "integration", KILN_POINT_SAMPLED, KILN_PRE_INTEGRATED, "KILN_POINT_SAMPLED or KILN_PRE_INTEGRATED");
  for (int i = 0; i < v.half_space_count; ++i)
    view.halfSpaces.push_back({vec(v.half_space_normal[i]), vec(v.half_space_point[i])});
  view.sphereClip = {vec(v.sphere_centre), v.sphere_inner, v.sphere_outer};
  view.shellRadii.assign(v.shell_radii, v.shell_radii + v.shell_count);
  view.camera.projection = static_cast<Projection>(v.projection);
  view.camera.eye = vec(v.eye);
  view.camera.lookAt = vec(v.look_at);
  view.camera.up = vec(v.up);
  view.camera.verticalFovDegrees = v.vertical_fov_degrees;
  view.camera.orthoHeight = v.ortho_height;
  view.width = v.width;
  view.height = v.height;
  view.precision = static_cast<PixelPrecision>(v.precision);
  view.step = v.step;
  view.opacityUnitLength = v.opacity_unit_length;
  view.nearDistance = v.near_distance;
  view.farDistance = v.far_distance;
  view.clipBox = {vec(v.clip_lo), vec(v.clip_hi)};
  view.earlyTermination = v.early_termination;
  view.background = {v.background[0], v.background[1], v.background[2], v.background[3]};
  view.reconstruction = static_cast<Reconstruction>(v.reconstruction);
  view.opacityCorrection = flag(v.opacity_correction, "opacity_correction", v.id, view.name);
  view.integration = static_cast<Integration>(v.integration);
  view.maxError = v.max_error;
  Effects& fx = view.effects;
  fx.shading = flag(v.shading, "shading", v.id, view.name);
  fx.headlight = flag(v.headlight, "headlight", v.id, view.name);
  fx.lightDirection = vec(v.light_direction);
  fx.ambient = v.ambient, fx.diffuse = v.diffuse, fx.specular = v.specular, fx.shininess = v.shininess;
  fx.depthCue = v.depth_cue;
  fx.cueNear = v.cue_near, fx.cueFar = v.cue_far;
  fx.maximumIntensity = flag(v.maximum_intensity, "maximum_intensity", v.id, view.name);
  fx.highlightWidth = v.highlight_width;
  fx.highlight = {v.highlight[0], v.highlight[1], v.highlight[2], v.highlight[3]};
  validate(view);
  return view;
}

// The inverse of toView, for the defaults and views read from files.
kiln_view fromView(const View& view) {
  kiln_view v;
  std::memset(&v, 0, sizeof v);
  v.struct_size = sizeof v;
  const auto fits = [&](std::size_t count, std::size_t capacity, const char* what) {
    if (count > capacity)
      throw InvalidArgument(fmt::format("view {} '{}' has {} {}; a kiln_view holds at most {}", view.id, view.name,
                                        count, what, capacity));
  };
  fits(view.halfSpaces.size(), KILN_MAX_HALF_SPACES, "half-spaces");
  fits(view.shellRadii.size(), KILN_MAX_SHELL_RADII, "shell radii");
  fits(view.name.size(), sizeof v.name - 1, "name characters");
  fits(view.renderer.size(), sizeof v.renderer - 1, "renderer-name characters");
  fits(view.outputPattern.size(), sizeof v.output_pattern - 1, "output-pattern characters");
  v.id = view.id;
  v.projection = static_cast<std::int32_t>(view.camera.projection);
  v.width = view.width;
  v.height = view.height;
  v.precision = static_cast<std::int32_t>(view.precision);
  put(v.eye, view.camera.eye);
  put(v.look_at, view.camera.lookAt);
  put(v.up, view.camera.up);
  put(v.clip_lo, view.clipBox.lo);
  put(v.clip_hi, view.clipBox.hi);
  v.vertical_fov_degrees = view.camera.verticalFovDegrees;
  v.ortho_height = view.camera.orthoHeight;
  v.step = view.step;
  v.opacity_unit_length = view.opacityUnitLength;
  v.near_distance = view.nearDistance;
  v.far_distance = view.farDistance;
  v.early_termination = view.earlyTermination;
  v.background[0] = view.background.r, v.background[1] = view.background.g;
  v.background[2] = view.background.b, v.background[3] = view.background.a;
  v.half_space_count = static_cast<std::int32_t>(view.halfSpaces.size());
  for (std::size_t i = 0; i < view.halfSpaces.size(); ++i) {
    put(v.half_space_normal[i], view.halfSpaces[i].normal);
    put(v.half_space_point[i], view.halfSpaces[i].point);
  }
  put(v.sphere_centre, view.sphereClip.centre);
  v.sphere_inner = view.sphereClip.innerRadius;
  v.sphere_outer = view.sphereClip.outerRadius;
  v.shell_count = static_cast<std::int32_t>(view.shellRadii.size());
  std::copy(view.shellRadii.begin(), view.shellRadii.end(), v.shell_radii);
  std::memcpy(v.name, view.name.data(), view.name.size());
  std::memcpy(v.renderer, view.renderer.data(), view.renderer.size());
  std::memcpy(v.output_pattern, view.outputPattern.data(), view.outputPattern.size());
  v.reconstruction = static_cast<std::int32_t>(view.reconstruction);
  v.opacity_correction = view.opacityCorrection;
  v.integration = static_cast<std::int32_t>(view.integration);
  v.max_error = view.maxError;
  const Effects& fx = view.effects;
  v.shading = fx.shading;
  v.headlight = fx.headlight;
  put(v.light_direction, fx.lightDirection);
  v.ambient = fx.ambient, v.diffuse = fx.diffuse, v.specular = fx.specular, v.shininess = fx.shininess;
  v.depth_cue = fx.depthCue;
  v.cue_near = fx.cueNear, v.cue_far = fx.cueFar;
  v.maximum_intensity = fx.maximumIntensity;
  v.highlight_width = fx.highlightWidth;
  v.highlight[0] = fx.highlight.r, v.highlight[1] = fx.highlight.g;
  v.highlight[2] = fx.highlight.b, v.highlight[3] = fx.highlight.a;
  return v;
}

// Copies `full` into a caller's struct of `size` bytes (a prefix of ours).
template <class T>
void deliver(const T& full, T* out, std::size_t size) {
  const std::size_t n = std::min(size, sizeof(T));
  std::memcpy(out, &full, n);
  if (n >= sizeof(std::uint32_t)) out->struct_size = static_cast<std::uint32_t>(n);
}

render::Brick toBrick(const kiln_brick& given) {
  const kiln_brick b = completed(given, kBrickSizes, "kiln_brick", kiln_brick_defaults_sized);
  render::Brick brick;
  brick.id = b.id;
  brick.size = {b.size[0], b.size[1], b.size[2]};
  if (b.ghost_exchange == 1 && (b.ghost_width < 1 || b.ghost_width > render::kMaxGhostWidth))
    throw InvalidArgument(fmt::format("brick {}: ghost_exchange with ghost_width {}; expected 1..{} layers to exchange",
                                      b.id, b.ghost_width, render::kMaxGhostWidth));
  brick.ghostWidth = b.ghost_exchange == 1 ? 0 : b.ghost_width;  // the array holds owned cells only
  brick.amrFactor = b.amr_factor;
  brick.cellOrigin = {b.cell_origin[0], b.cell_origin[1], b.cell_origin[2]};
  brick.grid = {vec(b.grid_origin), vec(b.cell_size)};
  if (b.centering != KILN_CELL_CENTRED && b.centering != KILN_NODE_CENTRED)
    throw InvalidArgument(fmt::format("brick {}: centering {}; expected KILN_CELL_CENTRED or KILN_NODE_CENTRED (0, 1)",
                                      b.id, b.centering));
  if (b.ghost_exchange != 0 && b.ghost_exchange != 1)
    throw InvalidArgument(fmt::format("brick {}: ghost_exchange {}; expected 0 or 1", b.id, b.ghost_exchange));
  brick.centering = static_cast<render::Centering>(b.centering);
  for (int a = 0; a < 3; ++a) {
    brick.domainCells[a] = b.domain_size[a];
    brick.coordinates[a] = b.coordinates[a];
  }
  return brick;
}

// The ghost width a render call exchanges, 0 when it does not; readable
// from any struct that holds the field, so a refused call still takes part
// (with a width it can take part with, when its own is refused).
int exchangedGhostWidth(const kiln_brick* b) {
  if (!b || b->struct_size < offsetof(kiln_brick, ghost_exchange) + sizeof b->ghost_exchange ||
      b->struct_size > sizeof *b || b->ghost_exchange != 1)
    return 0;
  return std::clamp(b->ghost_width, 1, render::kMaxGhostWidth);
}

[[noreturn]] void failWrite(const formats::WriteStatus& s) { throw IoError(s.error); }

// The cells' own arguments are read inside kiln_session::render, so a
// refusal of them is recorded as the view's loss and takes part in the ghost
// exchange like any other.
template <class T>
const T* notNull(const T* p, const char* what) {
  if (!p) throw InvalidArgument(fmt::format("{} is NULL", what));
  return p;
}

kiln_session& sessionOf(kiln_session* s) {
  if (!s) throw InvalidArgument("session is NULL");
  return *s;
}

// n_points points of f, r, g, b, a: the piecewise-linear transfer function.
render::TransferFunction transferFunction(std::int32_t n_points, const float* points) {
  if (n_points < 1) throw InvalidArgument(fmt::format("{} transfer-function points; expected at least 1", n_points));
  notNull(points, "points");
  std::vector<render::TransferFunction::ColorPoint> color;
  std::vector<render::TransferFunction::OpacityPoint> opacity;
  for (int i = 0; i < n_points; ++i) {
    const float* p = points + 5 * i;
    color.push_back({p[0], p[1], p[2], p[3]});
    opacity.push_back({p[0], p[4]});
  }
  return render::TransferFunction(std::move(color), std::move(opacity));
}

}  // namespace

thread_local std::string kiln::capi::lastError;

namespace {
// Set when the last error could not be kept (out of memory formatting it).
thread_local bool lastErrorLost = false;
}  // namespace

void kiln::capi::recordError(const char* function, const char* prefix, const char* what) noexcept {
  try {
    lastError = fmt::format("{}: {}{}", function, prefix, what);
    lastErrorLost = false;
  } catch (...) {
    lastError.clear();
    lastErrorLost = true;
  }
}

void kiln::capi::clearError() noexcept {
  lastError.clear();
  lastErrorLost = false;
}

void kiln_session::render(const kiln_view* v, const kiln_brick* b, const std::function<kiln::render::BrickCells()>& cells) {
  using namespace kiln;
  const int exchange = exchangedGhostWidth(b);
  bool handed = false;
  try {
    if (!session.inDump()) throw InvalidArgument("no dump step is open; call kiln_begin_dump first");
    if (!v) throw InvalidArgument("view is NULL");
    if (!b) throw InvalidArgument("brick is NULL");
    const View view = toView(*v);
    render::Brick brick = toBrick(*b);
    try {
      brick.cells = cells();
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(fmt::format("view {} '{}', brick {}: {}", view.id, view.name, brick.id, e.what()));
    }
    if (exchange > 0 && !exchangeReachesEveryBrick)
      throw InvalidArgument(fmt::format("brick {}: ghost exchange in a session of several writers opened with "
                                        "kiln_open; expected kiln_open_team (the neighbours' cells come over MPI)",
                                        brick.id));
    handed = true;
    if (exchange > 0)
      session.renderExchangingGhosts(view, brick, exchange);
    else
      session.render(view, brick);
  } catch (const std::exception& e) {
    // Refused before the session saw it: record the loss (and meet the
    // other bricks in the exchange) as the session does for its own refusals.
    if (!handed) session.refuse(v ? v->id : 0, e.what(), exchange);
    throw;
  }
}

extern "C" {

void kiln_view_defaults_sized(kiln_view* view, size_t size) {
  // Void: a failure (out of memory) leaves the struct as it was and says so
  // in kiln_last_error(); a success leaves the last error alone.
  try {
    if (view) deliver(fromView(View{}), view, size);
  } catch (...) {
    recordError("kiln_view_defaults", "", "out of memory");
  }
}

void kiln_brick_defaults_sized(kiln_brick* brick, size_t size) {
  if (!brick) return;
  kiln_brick b;
  std::memset(&b, 0, sizeof b);
  b.struct_size = sizeof b;
  b.amr_factor = 1;
  b.ghost_width = 1;
  for (int a = 0; a < 3; ++a) b.cell_size[a] = 1.0;
  b.centering = KILN_CELL_CENTRED;
  deliver(b, brick, size);
}

kiln_status kiln_open(kiln_session** session, const char* dump_root, uint32_t writer_index, uint32_t writer_count,
                      int32_t threads) {
  return guarded("kiln_open", [&] {
    if (!session || !dump_root) throw InvalidArgument("session and dump_root must not be NULL");
    *session = nullptr;
    if (writer_count == 0 || writer_index >= writer_count)
      throw InvalidArgument(fmt::format("writer {} of {}; expected writer_index < writer_count", writer_index, writer_count));
    if (threads < 0) throw InvalidArgument(fmt::format("threads {}; expected >= 0", threads));
    formats::DumpWriterOptions o;
    o.root = dump_root;
    o.writerIndex = writer_index;
    o.writerCount = writer_count;
    o.encode = formats::chooseCompression();  // a solver chooses without a rebuild
    *session = new kiln_session(std::make_unique<formats::DumpWriter>(std::move(o)), threads, nullptr, writer_count == 1);
  });
}

#if !KILN_HAVE_MPI
kiln_status kiln_open_team(kiln_session** session, const char* dump_root, int64_t comm, int32_t team_size,
                           int32_t threads) {
  return guarded("kiln_open_team", [&] {
    if (!session || !dump_root) throw InvalidArgument("session and dump_root must not be NULL");
    *session = nullptr;
    (void)comm, (void)team_size, (void)threads;
    throw Unsupported("this kiln was built without MPI (KILN_WITH_MPI=OFF); use kiln_open");
  });
}
#endif  // with MPI: kiln_team_c.cpp (kiln::capi_mpi)

kiln_status kiln_begin_dump(kiln_session* s, uint64_t dump_number) {
  return guarded("kiln_begin_dump", [&] {
    if (!s) throw InvalidArgument("session is NULL");
    if (s->session.inDump())
      throw InvalidArgument(fmt::format("dump {} is still open; call kiln_end_dump first", *s->session.dumpNumber()));
    s->session.beginDump(dump_number);
  });
}

kiln_status kiln_render_u8(kiln_session* s, const kiln_view* view, const kiln_brick* brick, const uint8_t* cells,
                           const float* color_table) {
  return guarded("kiln_render_u8", [&] {
    render::ColorTable table;
    sessionOf(s).render(view, brick, [&]() -> render::BrickCells {
      const float* entries = notNull(color_table, "color_table");
      for (std::size_t i = 0; i < 256; ++i)
        table[i] = {entries[4 * i], entries[4 * i + 1], entries[4 * i + 2], entries[4 * i + 3]};
      return render::ScaledByteCells{notNull(cells, "cells"), &table};
    });
  });
}

kiln_status kiln_render_f32(kiln_session* s, const kiln_view* view, const kiln_brick* brick, const float* cells,
                            float value_min, float value_max, int32_t n_points, const float* points) {
  return guarded("kiln_render_f32", [&] {
    std::optional<render::TransferFunction> transfer;
    sessionOf(s).render(view, brick, [&]() -> render::BrickCells {
      transfer = transferFunction(n_points, points);
      return render::Float32Cells{notNull(cells, "cells"), value_min, value_max, &*transfer};
    });
  });
}

kiln_status kiln_render_f64(kiln_session* s, const kiln_view* view, const kiln_brick* brick, const double* cells,
                            double value_min, double value_max, int32_t n_points, const float* points) {
  return guarded("kiln_render_f64", [&] {
    std::optional<render::TransferFunction> transfer;
    sessionOf(s).render(view, brick, [&]() -> render::BrickCells {
      transfer = transferFunction(n_points, points);
      return render::Float64Cells{notNull(cells, "cells"), value_min, value_max, &*transfer};
    });
  });
}

kiln_status kiln_render_rgb8(kiln_session* s, const kiln_view* view, const kiln_brick* brick, const uint8_t* cells,
                             float opacity) {
  return guarded("kiln_render_rgb8", [&] {
    sessionOf(s).render(view, brick, [&]() -> render::BrickCells { return render::Rgb8Cells{notNull(cells, "cells"), opacity}; });
  });
}

kiln_status kiln_render_rgba8(kiln_session* s, const kiln_view* view, const kiln_brick* brick, const uint8_t* cells) {
  return guarded("kiln_render_rgba8", [&] {
    sessionOf(s).render(view, brick, [&]() -> render::BrickCells { return render::Rgba8Cells{notNull(cells, "cells")}; });
  });
}

kiln_status kiln_end_dump(kiln_session* s) {
  return guarded("kiln_end_dump", [&] {
    if (!s) throw InvalidArgument("session is NULL");
    const bool open = s->session.inDump();
    const formats::WriteStatus status = s->session.endDump();  // takes part in team collectives even when not open
    if (!open) throw InvalidArgument(fmt::format("no dump step is open; call kiln_begin_dump first ({})", status.error));
    if (!status.ok()) failWrite(status);
  });
}

kiln_status kiln_flush(kiln_session* s) {
  return guarded("kiln_flush", [&] {
    if (!s) throw InvalidArgument("session is NULL");
    const formats::WriteStatus status = s->session.flush();
    if (!status.ok()) failWrite(status);
  });
}

kiln_status kiln_close(kiln_session* s) {
  return guarded("kiln_close", [&] {
    if (!s) return;
    std::unique_ptr<kiln_session> owned(s);
    const formats::WriteStatus status = owned->session.close();
    if (!status.ok()) failWrite(status);
  });
}

kiln_status kiln_end_run(const char* dump_root, uint64_t last_dump) {
  return guarded("kiln_end_run", [&] {
    if (!dump_root) throw InvalidArgument("dump_root must not be NULL");
    formats::writeEndMarker(dump_root, last_dump);
  });
}

kiln_status kiln_views_from_file_sized(const char* path, const double domain_lo[3], const double domain_hi[3],
                                       double cell, kiln_view* views, size_t view_size, int32_t capacity,
                                       int32_t* count) {
  return guarded("kiln_views_from_file", [&] {
    if (!path || !domain_lo || !domain_hi || !count || (capacity > 0 && !views))
      throw InvalidArgument("path, domain_lo, domain_hi, views and count must not be NULL");
    *count = 0;
    if (capacity < 0) throw InvalidArgument(fmt::format("capacity {}; expected >= 0 views", capacity));
    if (!published(view_size, kViewSizes))
      throw InvalidArgument(fmt::format("view size {}; expected sizeof(kiln_view) of a kiln.h, {}", view_size,
                                        fmt::join(kViewSizes, " or ")));
    const Box3 domain{{domain_lo[0], domain_lo[1], domain_lo[2]}, {domain_hi[0], domain_hi[1], domain_hi[2]}};
    const std::vector<View> loaded = formats::loadViews(path, domain, cell, 512, 512, [&](const std::string& warning) {
      std::fprintf(stderr, "kiln: %s: %s\n", path, warning.c_str());
    });
    if (static_cast<std::int64_t>(loaded.size()) > capacity)
      throw InvalidArgument(fmt::format("{}: {} views; the array holds {}", path, loaded.size(), capacity));
    auto* out = reinterpret_cast<unsigned char*>(views);
    for (std::size_t i = 0; i < loaded.size(); ++i)
      deliver(fromView(loaded[i]), reinterpret_cast<kiln_view*>(out + i * view_size), view_size);
    *count = static_cast<std::int32_t>(loaded.size());
  });
}

const char* kiln_last_error(void) {
  return lastErrorLost ? "kiln: out of memory while recording the last error" : lastError.c_str();
}

// Not in kiln.h: lets the Fortran module report the checks it makes itself
// (array extents) through kiln_last_error() like every other failure.
void kiln_fortran_report(const char* message) {
  try {
    lastError = message ? message : "";
    lastErrorLost = false;
  } catch (...) {
    lastError.clear();
    lastErrorLost = true;
  }
}

// Not in kiln.h: a render call the Fortran module refused itself (an array
// of the wrong shape), recorded as a refusal of the C library's own would be:
// the view's loss in the dump, and a part in the ghost exchange.
kiln_status kiln_fortran_refuse_render(kiln_session* s, const kiln_view* view, const kiln_brick* brick,
                                       const char* message) {
  return guarded("kiln_render", [&] {
    sessionOf(s).render(view, brick, [&]() -> render::BrickCells {
      throw InvalidArgument(message ? message : "refused by the Fortran module");
    });
  });
}

// Not in kiln.h: checks a view the Fortran namelist reader has just read,
// as the first render would, so a bad value is named with the file and group
// (`context`) instead of at the solver's first dump.
kiln_status kiln_fortran_check_view(const kiln_view* view, const char* context) {
  return guarded(context ? context : "kiln_fortran_check_view", [&] {
    if (!view) throw InvalidArgument("view must not be NULL");
    (void)toView(*view);
  });
}

// Not in kiln.h: the struct sizes this library was built with (0: kiln_view,
// 1: kiln_brick), so the Fortran test can check its mirrors field for field.
size_t kiln_fortran_struct_size(int32_t which) { return which == 0 ? sizeof(kiln_view) : sizeof(kiln_brick); }

const char* kiln_version(void) { return KILN_VERSION; }

int32_t kiln_api_version(void) { return KILN_API_VERSION; }

}  // extern "C"
