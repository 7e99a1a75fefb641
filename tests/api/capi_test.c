/* SPDX-License-Identifier: Apache-2.0 */
/* The C API, tested from C: defaults, a render + write round, and bad input
 * (NULLs, a zero-size brick, NaN/Inf cells, calls out of order, an
 * unwritable folder) giving a status and a message, never a crash. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "kiln.h"

static int failures = 0;

#define CHECK(cond)                                                 \
  do {                                                              \
    if (!(cond)) {                                                  \
      fprintf(stderr, "%s:%d: CHECK(%s) failed\n", __FILE__, __LINE__, #cond); \
      ++failures;                                                   \
    }                                                               \
  } while (0)

#define CHECK_ERROR(call, expected_status, fragment)                                    \
  do {                                                                                  \
    kiln_status s_ = (call);                                                            \
    if (s_ != (expected_status) || !strstr(kiln_last_error(), (fragment))) {            \
      fprintf(stderr, "%s:%d: %s gave %d '%s'; expected %d with '%s'\n", __FILE__, __LINE__, #call, \
              (int)s_, kiln_last_error(), (int)(expected_status), (fragment));          \
      ++failures;                                                                       \
    }                                                                                   \
  } while (0)

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const char* root = argv[1];
  char path[1024];

  kiln_view view;
  kiln_view_defaults(&view);
  CHECK(strcmp(view.renderer, "raycast") == 0);
  CHECK(view.precision == KILN_PRECISION_F16);
  view.width = 16;
  view.height = 16;
  view.eye[0] = 0.5, view.eye[1] = -3, view.eye[2] = 0.5;
  view.look_at[0] = 0.5, view.look_at[1] = 0.5, view.look_at[2] = 0.5;
  view.step = 1.0 / 16;
  view.opacity_unit_length = 1.0 / 8;
  snprintf(view.name, sizeof view.name, "c");

  kiln_brick brick;
  kiln_brick_defaults(&brick);
  CHECK(brick.amr_factor == 1 && brick.ghost_width == 1);
  for (int a = 0; a < 3; ++a) brick.size[a] = 8, brick.cell_size[a] = 1.0 / 8;
  float cells[10 * 10 * 10];
  for (int i = 0; i < 1000; ++i) cells[i] = 0.75f;
  const float points[10] = {0, 1, 1, 1, 0.0f, 1, 1, 0.5f, 0, 0.5f};

  kiln_session* s = NULL;
  CHECK_ERROR(kiln_open(NULL, root, 0, 1, 0), KILN_ERROR_INVALID_ARGUMENT, "kiln_open: session");
  CHECK_ERROR(kiln_open(&s, root, 1, 1, 0), KILN_ERROR_INVALID_ARGUMENT, "writer 1 of 1");
  CHECK(kiln_open(&s, root, 0, 1, 1) == KILN_OK);
  CHECK(strcmp(kiln_last_error(), "") == 0);

  CHECK_ERROR(kiln_render_f32(s, &view, &brick, cells, 0, 1, 2, points), KILN_ERROR_INVALID_ARGUMENT,
              "kiln_begin_dump first");
  CHECK(kiln_begin_dump(s, 5) == KILN_OK);
  CHECK_ERROR(kiln_begin_dump(s, 6), KILN_ERROR_INVALID_ARGUMENT, "dump 5 is still open");
  CHECK(kiln_render_f32(s, &view, &brick, cells, 0, 1, 2, points) == KILN_OK);

  /* Bad input: each is refused with a message, and the session goes on. */
  kiln_brick empty = brick;
  empty.size[1] = 0;
  CHECK_ERROR(kiln_render_f32(s, &view, &empty, cells, 0, 1, 2, points), KILN_ERROR_INVALID_ARGUMENT,
              "at least one cell");
  kiln_view bad = view;
  bad.step = 0;
  CHECK_ERROR(kiln_render_f32(s, &bad, &brick, cells, 0, 1, 2, points), KILN_ERROR_INVALID_ARGUMENT, "step 0");
  bad = view;
  bad.width = 17; /* same id, different view */
  CHECK_ERROR(kiln_render_f32(s, &bad, &brick, cells, 0, 1, 2, points), KILN_ERROR_INVALID_ARGUMENT, "differs");
  CHECK_ERROR(kiln_render_f32(s, &view, &brick, cells, 1, 0, 2, points), KILN_ERROR_INVALID_ARGUMENT,
              "value range");
  CHECK_ERROR(kiln_render_f32(s, &view, &brick, NULL, 0, 1, 2, points), KILN_ERROR_INVALID_ARGUMENT, "NULL");
  const float unsorted[10] = {1, 1, 1, 1, 0.5f, 0, 1, 1, 1, 0.5f};
  CHECK_ERROR(kiln_render_f32(s, &view, &brick, cells, 0, 1, 2, unsorted), KILN_ERROR_INVALID_ARGUMENT,
              "ascending");
  /* NaN and Inf cells render (NaN transparent, Inf at the range end), no crash. */
  kiln_view nanview = view;
  nanview.id = 1;
  snprintf(nanview.name, sizeof nanview.name, "nan");
  cells[333] = NAN;
  cells[444] = INFINITY;
  cells[555] = -INFINITY;
  CHECK(kiln_render_f32(s, &nanview, &brick, cells, 0, 1, 2, points) == KILN_OK);
  unsigned char rgba[10 * 10 * 10 * 4];
  memset(rgba, 200, sizeof rgba);
  kiln_view rgbaview = view;
  rgbaview.id = 2;
  snprintf(rgbaview.name, sizeof rgbaview.name, "rgba");
  CHECK(kiln_render_rgba8(s, &rgbaview, &brick, rgba) == KILN_OK);
  CHECK(kiln_end_dump(s) == KILN_OK);
  CHECK(kiln_flush(s) == KILN_OK);
  CHECK(kiln_close(s) == KILN_OK);
  CHECK(kiln_close(NULL) == KILN_OK);

  struct stat st;
  snprintf(path, sizeof path, "%s/dump.000005/rank.000000.kiln", root);
  CHECK(stat(path, &st) == 0 && st.st_size > 0);

  /* The end-of-run marker `kiln finish --follow` stops at. */
  CHECK(kiln_end_run(root, 5) == KILN_OK);
  snprintf(path, sizeof path, "%s/run.end", root);
  FILE* marker = fopen(path, "r");
  unsigned long long last = 0;
  CHECK(marker && fscanf(marker, "%llu", &last) == 1 && last == 5);
  fclose(marker);
  CHECK_ERROR(kiln_end_run(NULL, 1), KILN_ERROR_INVALID_ARGUMENT, "dump_root");

  /* A bad output pattern is refused with the view named. */
  {
    kiln_session* p = NULL;
    kiln_view patterned = view;
    snprintf(patterned.output_pattern, sizeof patterned.output_pattern, "%s", "{view}/no-dump-number");
    CHECK(kiln_open(&p, root, 0, 1, 1) == KILN_OK);
    CHECK(kiln_begin_dump(p, 6) == KILN_OK);
    CHECK_ERROR(kiln_render_f32(p, &patterned, &brick, cells, 0, 1, 2, points), KILN_ERROR_INVALID_ARGUMENT,
                "output pattern");
    CHECK(kiln_close(p) == KILN_OK);
  }

  /* An unwritable folder: reported at flush (the write is in the background). */
  snprintf(path, sizeof path, "%s/dump.000005/rank.000000.kiln/below", root);
  CHECK(kiln_open(&s, path, 0, 1, 1) == KILN_OK);
  CHECK(kiln_begin_dump(s, 1) == KILN_OK);
  CHECK(kiln_render_rgba8(s, &view, &brick, rgba) == KILN_OK);
  CHECK(kiln_end_dump(s) == KILN_OK);
  CHECK_ERROR(kiln_flush(s), KILN_ERROR_IO, "not written");
  CHECK(kiln_close(s) == KILN_OK);

#ifndef KILN_TEST_HAVE_MPI
  CHECK_ERROR(kiln_open_team(&s, root, 0, 2, 0), KILN_ERROR_UNSUPPORTED, "without MPI");
#endif
  printf("capi_test: %s (%d failures), kiln %s\n", failures ? "FAILED" : "passed", failures, kiln_version());
  return failures ? 1 : 0;
}
