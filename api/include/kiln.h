/* SPDX-License-Identifier: Apache-2.0 */
/* kiln's C API (C99): what a solver calls in its time loop.
 *
 *   kiln_session* s;
 *   kiln_open(&s, "dumps", rank, nranks, 0);          // or kiln_open_team() under MPI
 *   for each dump step:
 *     kiln_begin_dump(s, step);
 *     kiln_render_f32(s, &view, &brick, cells, 0.f, 1.f, npoints, points);   // per view
 *     kiln_end_dump(s);                                // queued; written in the background
 *   kiln_close(s);
 *
 * Every render call carries every parameter of its view. Functions return a
 * kiln_status; on failure kiln_last_error() gives a message that names the
 * call, the view or brick and what is wrong. No call aborts or exits, and no
 * C++ exception crosses this interface. A session is used by one thread.
 *
 * ABI policy. kiln_view and kiln_brick begin with struct_size, which
 * kiln_view_defaults() and kiln_brick_defaults() set to the size the caller
 * was compiled with (they are macros over the *_sized functions). New fields
 * are only ever appended; a library reading a struct smaller than its own
 * (a solver built against an older kiln.h) uses the defaults for the fields
 * the caller does not have; any other struct_size (one no kiln.h has had)
 * is refused. Fields are never removed or reordered and enum
 * values never change meaning within a major version (KILN_API_VERSION
 * counts the additions). Link-time compatibility follows libkiln.so's
 * SONAME, which changes only when this policy cannot hold. */
#ifndef KILN_H
#define KILN_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* 1: the first round; 2: struct_size, accuracy and effects, double cells,
 * node-centred and rectilinear bricks, ghost exchange, views from files;
 * 3: pre-integration and the error budget (kiln_view.integration, .max_error). */
#define KILN_API_VERSION 3

typedef enum kiln_status {
  KILN_OK = 0,
  KILN_ERROR_INVALID_ARGUMENT = 1, /* a bad view, brick, cell array or call order */
  KILN_ERROR_IO = 2,               /* a dump could not be written, a file not read */
  KILN_ERROR_FORMAT = 3,
  KILN_ERROR_OUT_OF_MEMORY = 4,
  KILN_ERROR_UNSUPPORTED = 5,      /* e.g. teams in a build without MPI */
  KILN_ERROR_INTERNAL = 6
} kiln_status;

enum { KILN_PERSPECTIVE = 0, KILN_ORTHOGRAPHIC = 1, KILN_LONLAT = 2, KILN_NORTH_POLE = 3, KILN_SOUTH_POLE = 4,
       KILN_SPHERE = 5 /* the whole sphere, equirectangular, latitudes +90..-90 */ };
enum { KILN_MAX_HALF_SPACES = 3, KILN_MAX_SHELL_RADII = 65 };
enum { KILN_PRECISION_U8 = 0, KILN_PRECISION_U16 = 1, KILN_PRECISION_F16 = 2, KILN_PRECISION_F32 = 3 };
enum { KILN_TRILINEAR = 0, KILN_NEAREST = 1, KILN_CUBIC_BSPLINE = 2 };
enum { KILN_POINT_SAMPLED = 0, KILN_PRE_INTEGRATED = 1 };
enum { KILN_CELL_CENTRED = 0, KILN_NODE_CENTRED = 1 };

/* One view: camera, image, sampling, clipping, accuracy, effects, finish
 * parameters. Fill with kiln_view_defaults(), then set what differs. */
typedef struct kiln_view {
  uint32_t struct_size; /* set by kiln_view_defaults(); see the ABI policy above */
  uint32_t id;
  int32_t projection; /* KILN_PERSPECTIVE, _ORTHOGRAPHIC; from the eye as a centre: _LONLAT
                         (latitudes +45..-45), _NORTH_POLE, _SOUTH_POLE (up = north, look_at = longitude 0) */
  int32_t width, height;
  int32_t precision;  /* partial pixels in dumps: KILN_PRECISION_*; default F16 */
  double eye[3], look_at[3], up[3];
  double vertical_fov_degrees; /* perspective */
  double ortho_height;         /* orthographic: world height of the image */
  double step;                 /* world distance between samples along a ray */
  double opacity_unit_length;  /* table alphas are opacities of this length */
  double near_distance, far_distance;
  double clip_lo[3], clip_hi[3]; /* half-open clip box; +-HUGE_VAL for none */
  double early_termination;      /* a ray stops, opaque, at this opacity; 1 disables */
  float background[4];           /* premultiplied RGBA the finish job composites over */
  int32_t half_space_count;      /* keeps dot(normal, p - point) >= 0 for each (hemispheres, octants) */
  int32_t shell_count;           /* 0, or >= 2 radii: layer i holds r_i <= |p - sphere_centre| < r_i+1 */
  double half_space_normal[KILN_MAX_HALF_SPACES][3];
  double half_space_point[KILN_MAX_HALF_SPACES][3];
  double sphere_centre[3];       /* sphere clip: keeps sphere_inner <= |p - centre| < sphere_outer */
  double sphere_inner, sphere_outer;
  double shell_radii[KILN_MAX_SHELL_RADII];
  char name[64];                 /* images are NAME.NNNNNN.png; NUL-terminated */
  char renderer[32];             /* "raycast" */
  char output_pattern[128];      /* image names without extension: {view}, {dump}, {layer}, subfolders
                                    ("shells/{view}/{dump}.L{layer}"); "" for NAME.NNNNNN */
  /* Accuracy and effects (API 2). */
  int32_t reconstruction;        /* KILN_TRILINEAR (default), KILN_NEAREST, KILN_CUBIC_BSPLINE */
  int32_t opacity_correction;    /* 1 (default): alphas corrected for the step; 0: used per sample */
  int32_t shading;               /* 1: gradient (Blinn-Phong) shading */
  int32_t headlight;             /* 1 (default): light along the ray; 0: from light_direction */
  double light_direction[3];     /* towards the light, world space */
  float ambient, diffuse, specular, shininess;
  float depth_cue;               /* 0 (off) .. 1: colour fades by this from cue_near to cue_far */
  int32_t maximum_intensity;     /* 1: the brightest value along each ray instead of compositing */
  double cue_near, cue_far;      /* ray distances */
  double highlight_width;        /* > 0: samples this close to a half-space plane take highlight */
  float highlight[4];            /* premultiplied RGBA */
  /* API 3. */
  int32_t integration;           /* KILN_POINT_SAMPLED (default), KILN_PRE_INTEGRATED: each step's exact
                                    integral for a linear change of value (scalar cells only) */
  double max_error;              /* 0 (default): every lattice sample. > 0: the error budget, each pixel's
                                    premultiplied channels within it of the converged render of the same
                                    cells; kiln steps 2, 4 or 8 samples where its per-block estimate allows */
} kiln_view;

/* The brick one rank owns, as a view of its cell array: x fastest (Fortran
 * order), size[i] + 2 * ghost_width values per axis in memory (size[i] with
 * ghost_exchange). */
typedef struct kiln_brick {
  uint32_t struct_size;    /* set by kiln_brick_defaults(); see the ABI policy above */
  uint32_t id;             /* unique in the step; usually the rank */
  int32_t size[3];         /* owned cells (or nodes) per axis, ghosts excluded */
  int32_t ghost_width;     /* ghost layers on every side; 1 makes any split match one brick */
  int32_t amr_factor;      /* 1; >1 refined (cells 1/f of level 0), <0 coarsened */
  int64_t cell_origin[3];  /* first owned cell (node), in this brick's own cells */
  double grid_origin[3];   /* world position of the level-0 grid's corner (node-centred: node 0) */
  double cell_size[3];     /* world size of a level-0 cell (node spacing) */
  /* API 2. */
  int32_t centering;       /* KILN_CELL_CENTRED (default): values at cell centres, the brick's box
                              is its cells' faces; KILN_NODE_CENTRED: values at nodes, the box spans
                              its first owned node to the first node of the next brick */
  int32_t ghost_exchange;  /* 1: the array holds the owned values only; kiln exchanges ghost_width
                              layers with the neighbouring bricks over the session's communicator
                              (kiln_open_team; the call is then collective) and clamps at the domain's
                              edges. 0 (default): the array holds its ghost layers. */
  int64_t domain_size[3];  /* cells (nodes) of the whole grid per axis, or 0 (default) if unknown:
                              where the domain ends (a node-centred brick's box stops at the last
                              node; ghost exchange clamps there) */
  const double* coordinates[3]; /* NULL (default): uniform spacing cell_size. Otherwise a stretched
                              axis: the positions of the array's cell faces (cell-centred:
                              size + 2 ghost_width + 1 values) or nodes (node-centred: size + 2
                              ghost_width values), ascending, the same global values in every brick.
                              Needs amr_factor 1. */
} kiln_brick;

typedef struct kiln_session kiln_session;

void kiln_view_defaults_sized(kiln_view* view, size_t size);
void kiln_brick_defaults_sized(kiln_brick* brick, size_t size);
#define kiln_view_defaults(view) kiln_view_defaults_sized((view), sizeof(kiln_view))
#define kiln_brick_defaults(brick) kiln_brick_defaults_sized((brick), sizeof(kiln_brick))

/* One dump file per process: this process is writer `writer_index` of
 * `writer_count`. threads: render threads per call (0: the cores this
 * process may run on, its CPU affinity). */
kiln_status kiln_open(kiln_session** session, const char* dump_root, uint32_t writer_index,
                      uint32_t writer_count, int32_t threads);
/* MPI teams (collective over the communicator): team_size consecutive ranks
 * share one dump file per step (1: a file per rank). The communicator is
 * passed as a Fortran handle: from C, kiln_open_team(&s, root,
 * MPI_Comm_c2f(MPI_COMM_WORLD), 16, 0). Ghost exchange needs a session
 * opened this way. KILN_ERROR_UNSUPPORTED in builds without MPI. */
kiln_status kiln_open_team(kiln_session** session, const char* dump_root, int64_t comm, int32_t team_size,
                           int32_t threads);

kiln_status kiln_begin_dump(kiln_session* session, uint64_t dump_number);

/* 1-byte cells scaled to a color table of 256 straight RGBA entries
 * (color_table[4*i + c]; alpha per opacity_unit_length). */
kiln_status kiln_render_u8(kiln_session* session, const kiln_view* view, const kiln_brick* brick,
                           const uint8_t* cells, const float* color_table);
/* float cells; [value_min, value_max] maps to f in [0,1] of a piecewise-linear
 * transfer function of n_points points (points[5*i..]: f, r, g, b, a; f ascending). */
kiln_status kiln_render_f32(kiln_session* session, const kiln_view* view, const kiln_brick* brick,
                            const float* cells, float value_min, float value_max, int32_t n_points,
                            const float* points);
/* double cells (real(8)), as kiln_render_f32: converted brick by brick to
 * float, where kiln renders (see docs/SOLVER_GUIDE.md for what it costs). */
kiln_status kiln_render_f64(kiln_session* session, const kiln_view* view, const kiln_brick* brick,
                            const double* cells, double value_min, double value_max, int32_t n_points,
                            const float* points);
/* 3-byte straight RGB cells with one opacity; 4-byte straight RGBA cells. */
kiln_status kiln_render_rgb8(kiln_session* session, const kiln_view* view, const kiln_brick* brick,
                             const uint8_t* cells, float opacity);
kiln_status kiln_render_rgba8(kiln_session* session, const kiln_view* view, const kiln_brick* brick,
                              const uint8_t* cells);

/* Hands the step to the writer: returns once it is queued (a full queue waits). */
kiln_status kiln_end_dump(kiln_session* session);
/* Waits until every queued step is written. */
kiln_status kiln_flush(kiln_session* session);
/* Flushes and frees the session (NULL is fine). Collective for team sessions. */
kiln_status kiln_close(kiln_session* session);

/* Marks the end of the run: writes DUMP_ROOT/run.end holding last_dump, so
   `kiln finish --follow` stops once every step up to it is finished. Call it
   once (e.g. on rank 0 after a barrier), after every session is closed. */
kiln_status kiln_end_run(const char* dump_root, uint64_t last_dump);

/* Views from a views file (TOML, one [[view]] table per view; README "Views
 * file"), so a run changes its cameras without a rebuild. Positions are
 * fractions of the domain box [domain_lo, domain_hi], steps in units of
 * `cell`. Fills views[0..capacity) and sets *count; KILN_ERROR_INVALID_ARGUMENT
 * naming the file, view and key for a bad file, or when it holds more than
 * `capacity` views. */
kiln_status kiln_views_from_file_sized(const char* path, const double domain_lo[3], const double domain_hi[3],
                                       double cell, kiln_view* views, size_t view_size, int32_t capacity,
                                       int32_t* count);
#define kiln_views_from_file(path, lo, hi, cell, views, capacity, count) \
  kiln_views_from_file_sized((path), (lo), (hi), (cell), (views), sizeof(kiln_view), (capacity), (count))

/* The message of this thread's last failed call ("" after a success). */
const char* kiln_last_error(void);
const char* kiln_version(void);
/* KILN_API_VERSION of the library this program runs against. */
int32_t kiln_api_version(void);

#ifdef __cplusplus
}
#endif

#endif /* KILN_H */
