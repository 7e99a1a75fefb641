// SPDX-License-Identifier: Apache-2.0
// The C API: converts C structs to kiln types and back, and is the exception
// firewall. Every entry point runs inside guarded(), which maps exceptions to
// a kiln_status and a thread-local message; nothing escapes to the caller.
#include "kiln.h"

#include <cstring>
#include <map>
#include <memory>
#include <new>

#include <fmt/format.h>

#include "kiln/core/error.h"
#include "kiln/formats/dump_folder.h"
#include "kiln/formats/dump_writer.h"
#include "kiln/insitu/session.h"
#if KILN_HAVE_MPI
#include "kiln/formats/team_writer.h"
#endif

namespace {

using namespace kiln;

thread_local std::string lastError;

// A feature this build lacks (e.g. MPI teams without KILN_WITH_MPI).
class Unsupported : public kiln::Error {
 public:
  using kiln::Error::Error;
};

std::string fixedString(const char* text, std::size_t capacity) { return std::string(text, strnlen(text, capacity)); }

View toView(const kiln_view& v) {
  View view;
  view.id = v.id;
  view.name = fixedString(v.name, sizeof v.name);
  view.renderer = fixedString(v.renderer, sizeof v.renderer);
  view.outputPattern = fixedString(v.output_pattern, sizeof v.output_pattern);
  if (v.projection < KILN_PERSPECTIVE || v.projection > KILN_SPHERE)
    throw InvalidArgument(fmt::format("view {} '{}': projection {}; expected KILN_PERSPECTIVE .. KILN_SPHERE (0..5)",
                                      v.id, view.name, v.projection));
  if (v.half_space_count < 0 || v.half_space_count > KILN_MAX_HALF_SPACES)
    throw InvalidArgument(fmt::format("view {} '{}': half_space_count {}; expected 0..{}", v.id, view.name,
                                      v.half_space_count, static_cast<int>(KILN_MAX_HALF_SPACES)));
  if (v.shell_count < 0 || v.shell_count > KILN_MAX_SHELL_RADII)
    throw InvalidArgument(fmt::format("view {} '{}': shell_count {}; expected 0..{}", v.id, view.name, v.shell_count,
                                      static_cast<int>(KILN_MAX_SHELL_RADII)));
  for (int i = 0; i < v.half_space_count; ++i)
    view.halfSpaces.push_back({{v.half_space_normal[i][0], v.half_space_normal[i][1], v.half_space_normal[i][2]},
                               {v.half_space_point[i][0], v.half_space_point[i][1], v.half_space_point[i][2]}});
  view.sphereClip = {{v.sphere_centre[0], v.sphere_centre[1], v.sphere_centre[2]}, v.sphere_inner, v.sphere_outer};
  view.shellRadii.assign(v.shell_radii, v.shell_radii + v.shell_count);
  if (v.precision < KILN_PRECISION_U8 || v.precision > KILN_PRECISION_F32)
    throw InvalidArgument(fmt::format("view {} '{}': precision {}; expected KILN_PRECISION_U8..F32 (0..3)", v.id,
                                      view.name, v.precision));
  view.camera.projection = static_cast<Projection>(v.projection);
  view.camera.eye = {v.eye[0], v.eye[1], v.eye[2]};
  view.camera.lookAt = {v.look_at[0], v.look_at[1], v.look_at[2]};
  view.camera.up = {v.up[0], v.up[1], v.up[2]};
  view.camera.verticalFovDegrees = v.vertical_fov_degrees;
  view.camera.orthoHeight = v.ortho_height;
  view.width = v.width;
  view.height = v.height;
  view.precision = static_cast<PixelPrecision>(v.precision);
  view.step = v.step;
  view.opacityUnitLength = v.opacity_unit_length;
  view.nearDistance = v.near_distance;
  view.farDistance = v.far_distance;
  view.clipBox = {{v.clip_lo[0], v.clip_lo[1], v.clip_lo[2]}, {v.clip_hi[0], v.clip_hi[1], v.clip_hi[2]}};
  view.earlyTermination = v.early_termination;
  view.background = {v.background[0], v.background[1], v.background[2], v.background[3]};
  validate(view);
  return view;
}

render::Brick toBrick(const kiln_brick& b) {
  render::Brick brick;
  brick.id = b.id;
  brick.size = {b.size[0], b.size[1], b.size[2]};
  brick.ghostWidth = b.ghost_width;
  brick.amrFactor = b.amr_factor;
  brick.cellOrigin = {b.cell_origin[0], b.cell_origin[1], b.cell_origin[2]};
  brick.grid = {{b.grid_origin[0], b.grid_origin[1], b.grid_origin[2]}, {b.cell_size[0], b.cell_size[1], b.cell_size[2]}};
  return brick;
}

template <class F>
kiln_status guarded(const char* function, F&& body) {
  try {
    body();
    lastError.clear();
    return KILN_OK;
  } catch (const InvalidArgument& e) {
    lastError = fmt::format("{}: {}", function, e.what());
    return KILN_ERROR_INVALID_ARGUMENT;
  } catch (const IoError& e) {
    lastError = fmt::format("{}: {}", function, e.what());
    return KILN_ERROR_IO;
  } catch (const FormatError& e) {
    lastError = fmt::format("{}: {}", function, e.what());
    return KILN_ERROR_FORMAT;
  } catch (const Unsupported& e) {
    lastError = fmt::format("{}: {}", function, e.what());
    return KILN_ERROR_UNSUPPORTED;
  } catch (const std::bad_alloc&) {
    lastError = fmt::format("{}: out of memory", function);
    return KILN_ERROR_OUT_OF_MEMORY;
  } catch (const std::exception& e) {
    lastError = fmt::format("{}: internal error: {}", function, e.what());
    return KILN_ERROR_INTERNAL;
  } catch (...) {
    lastError = fmt::format("{}: internal error (unknown exception)", function);
    return KILN_ERROR_INTERNAL;
  }
}

[[noreturn]] void failWrite(const formats::WriteStatus& s) { throw IoError(s.error); }

}  // namespace

// The C handle is the C++ session, nothing more.
struct kiln_session {
  explicit kiln_session(std::unique_ptr<formats::DumpSink> sink, int threads)
      : session(std::move(sink), insitu::SessionOptions{threads, {}}) {}
  insitu::Session session;

  void render(const kiln_view* v, const kiln_brick* b, render::BrickCells cells) {
    if (!session.inDump()) throw InvalidArgument("no dump step is open; call kiln_begin_dump first");
    if (!v || !b) throw InvalidArgument("view and brick must not be NULL");
    render::Brick brick = toBrick(*b);
    brick.cells = cells;
    session.render(toView(*v), brick);
  }
};

extern "C" {

void kiln_view_defaults(kiln_view* view) {
  if (!view) return;
  const View d;
  std::memset(view, 0, sizeof *view);
  view->id = d.id;
  view->projection = static_cast<int32_t>(d.camera.projection);
  view->width = d.width;
  view->height = d.height;
  view->precision = static_cast<int32_t>(d.precision);
  const Vec3 eye = d.camera.eye, at = d.camera.lookAt, up = d.camera.up;
  for (int a = 0; a < 3; ++a) {
    view->eye[a] = eye[a];
    view->look_at[a] = at[a];
    view->up[a] = up[a];
    view->clip_lo[a] = d.clipBox.lo[a];
    view->clip_hi[a] = d.clipBox.hi[a];
  }
  view->vertical_fov_degrees = d.camera.verticalFovDegrees;
  view->ortho_height = d.camera.orthoHeight;
  view->step = d.step;
  view->opacity_unit_length = d.opacityUnitLength;
  view->near_distance = d.nearDistance;
  view->far_distance = d.farDistance;
  view->early_termination = d.earlyTermination;
  view->sphere_inner = d.sphereClip.innerRadius;
  view->sphere_outer = d.sphereClip.outerRadius;
  view->background[0] = d.background.r;
  view->background[1] = d.background.g;
  view->background[2] = d.background.b;
  view->background[3] = d.background.a;
  std::snprintf(view->name, sizeof view->name, "%s", d.name.c_str());
  std::snprintf(view->renderer, sizeof view->renderer, "%s", d.renderer.c_str());
}

void kiln_brick_defaults(kiln_brick* brick) {
  if (!brick) return;
  std::memset(brick, 0, sizeof *brick);
  brick->amr_factor = 1;
  brick->ghost_width = 1;
  for (int a = 0; a < 3; ++a) brick->cell_size[a] = 1.0;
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
    *session = new kiln_session(std::make_unique<formats::DumpWriter>(std::move(o)), threads);
  });
}

kiln_status kiln_open_team(kiln_session** session, const char* dump_root, int64_t comm, int32_t team_size,
                           int32_t threads) {
  return guarded("kiln_open_team", [&] {
    if (!session || !dump_root) throw InvalidArgument("session and dump_root must not be NULL");
    *session = nullptr;
#if KILN_HAVE_MPI
    if (threads < 0) throw InvalidArgument(fmt::format("threads {}; expected >= 0", threads));
    formats::DumpWriterOptions o;
    o.root = dump_root;
    *session = new kiln_session(
        std::make_unique<formats::TeamDumpWriter>(MPI_Comm_f2c(static_cast<MPI_Fint>(comm)), team_size, std::move(o)),
        threads);
#else
    (void)comm, (void)team_size, (void)threads;
    throw Unsupported("this kiln was built without MPI (KILN_WITH_MPI=OFF); use kiln_open");
#endif
  });
}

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
    if (!s || !cells || !color_table) throw InvalidArgument("session, cells and color_table must not be NULL");
    render::ColorTable table;
    for (int i = 0; i < 256; ++i)
      table[static_cast<std::size_t>(i)] = {color_table[4 * i], color_table[4 * i + 1], color_table[4 * i + 2],
                                            color_table[4 * i + 3]};
    s->render(view, brick, render::ScaledByteCells{cells, &table});
  });
}

kiln_status kiln_render_f32(kiln_session* s, const kiln_view* view, const kiln_brick* brick, const float* cells,
                            float value_min, float value_max, int32_t n_points, const float* points) {
  return guarded("kiln_render_f32", [&] {
    if (!s || !cells || !points) throw InvalidArgument("session, cells and points must not be NULL");
    if (n_points < 1) throw InvalidArgument(fmt::format("{} transfer-function points; expected at least 1", n_points));
    std::vector<render::TransferFunction::ColorPoint> color;
    std::vector<render::TransferFunction::OpacityPoint> opacity;
    for (int i = 0; i < n_points; ++i) {
      const float* p = points + 5 * i;
      color.push_back({p[0], p[1], p[2], p[3]});
      opacity.push_back({p[0], p[4]});
    }
    const render::TransferFunction transfer(std::move(color), std::move(opacity));
    s->render(view, brick, render::Float32Cells{cells, value_min, value_max, &transfer});
  });
}

kiln_status kiln_render_rgb8(kiln_session* s, const kiln_view* view, const kiln_brick* brick, const uint8_t* cells,
                             float opacity) {
  return guarded("kiln_render_rgb8", [&] {
    if (!s || !cells) throw InvalidArgument("session and cells must not be NULL");
    s->render(view, brick, render::Rgb8Cells{cells, opacity});
  });
}

kiln_status kiln_render_rgba8(kiln_session* s, const kiln_view* view, const kiln_brick* brick, const uint8_t* cells) {
  return guarded("kiln_render_rgba8", [&] {
    if (!s || !cells) throw InvalidArgument("session and cells must not be NULL");
    s->render(view, brick, render::Rgba8Cells{cells});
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

const char* kiln_last_error(void) { return lastError.c_str(); }

// Not in kiln.h: lets the Fortran module report the checks it makes itself
// (array extents) through kiln_last_error() like every other failure.
void kiln_fortran_report(const char* message) { lastError = message ? message : ""; }

const char* kiln_version(void) { return KILN_VERSION; }

}  // extern "C"
