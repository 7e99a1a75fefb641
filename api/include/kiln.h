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
 * C++ exception crosses this interface. A session is used by one thread. */
#ifndef KILN_H
#define KILN_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum kiln_status {
  KILN_OK = 0,
  KILN_ERROR_INVALID_ARGUMENT = 1, /* a bad view, brick, cell array or call order */
  KILN_ERROR_IO = 2,               /* a dump could not be written */
  KILN_ERROR_FORMAT = 3,
  KILN_ERROR_OUT_OF_MEMORY = 4,
  KILN_ERROR_UNSUPPORTED = 5,      /* e.g. teams in a build without MPI */
  KILN_ERROR_INTERNAL = 6
} kiln_status;

enum { KILN_PERSPECTIVE = 0, KILN_ORTHOGRAPHIC = 1, KILN_LONLAT = 2, KILN_NORTH_POLE = 3, KILN_SOUTH_POLE = 4,
       KILN_SPHERE = 5 /* the whole sphere, equirectangular, latitudes +90..-90 */ };
enum { KILN_MAX_HALF_SPACES = 3, KILN_MAX_SHELL_RADII = 65 };
enum { KILN_PRECISION_U8 = 0, KILN_PRECISION_U16 = 1, KILN_PRECISION_F16 = 2, KILN_PRECISION_F32 = 3 };

/* One view: camera, image, sampling, clipping, finish parameters.
 * Fill with kiln_view_defaults(), then set what differs. */
typedef struct kiln_view {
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
  double early_termination;      /* stop a ray at this opacity; 1 disables */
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
} kiln_view;

/* The brick one rank owns, as a view of its cell array: x fastest (Fortran
 * order), size[i] + 2 * ghost_width cells per axis in memory. */
typedef struct kiln_brick {
  uint32_t id;             /* unique in the step; usually the rank */
  int32_t size[3];         /* owned cells per axis, ghosts excluded */
  int32_t ghost_width;     /* ghost layers on every side; 1 makes any split match one brick */
  int32_t amr_factor;      /* 1; >1 refined (cells 1/f of level 0), <0 coarsened */
  int64_t cell_origin[3];  /* first owned cell, in this brick's own cells */
  double grid_origin[3];   /* world position of the level-0 grid's corner */
  double cell_size[3];     /* world size of a level-0 cell */
} kiln_brick;

typedef struct kiln_session kiln_session;

void kiln_view_defaults(kiln_view* view);
void kiln_brick_defaults(kiln_brick* brick);

/* One dump file per process: this process is writer `writer_index` of
 * `writer_count`. threads: render threads per call (0: all). */
kiln_status kiln_open(kiln_session** session, const char* dump_root, uint32_t writer_index,
                      uint32_t writer_count, int32_t threads);
/* MPI teams (collective over the communicator): team_size consecutive ranks
 * share one dump file per step. The communicator is passed as a Fortran
 * handle: from C, kiln_open_team(&s, root, MPI_Comm_c2f(MPI_COMM_WORLD), 16, 0).
 * KILN_ERROR_UNSUPPORTED in builds without MPI. */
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

/* The message of this thread's last failed call ("" after a success). */
const char* kiln_last_error(void);
const char* kiln_version(void);

#ifdef __cplusplus
}
#endif

#endif /* KILN_H */
