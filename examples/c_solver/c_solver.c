/* SPDX-License-Identifier: Apache-2.0 */
/* A small MPI "solver" in C that uses kiln as a real one would: a brick per
 * rank with one ghost layer, a time loop over an analytic moving field (the
 * demo's star), a render call per view per step, and one dump file per team
 * per step. `kiln finish DUMPDIR --out IMAGES` turns the dumps into the same
 * images as `kiln demo --bricks 1x1x1 --grid N --image WxH`.
 *
 *   mpirun -np 4 c_solver DUMPDIR [--grid N] [--image WxH] [--dumps K] [--team T] */
#include <math.h>
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "kiln.h"

/* The star: the formula of kiln's jobs/src/star_field.cpp. */
static float star_value(double x, double y, double z, double time) {
  const double pi = 3.14159265358979323846;
  const double r = sqrt(x * x + y * y + z * z);
  if (r >= 1.0) return 0.0f;
  double c = r > 0 ? z / r : 1.0;
  c = c < -1 ? -1 : (c > 1 ? 1 : c);
  const double theta = r > 0 ? acos(c) : 0.0, phi = atan2(y, x);
  const double core = exp(-(r * r) / (0.28 * 0.28));
  const double shells = 0.5 + 0.5 * sin(2 * pi * 5 * r - 1.5 * time);
  const double s2 = sin(theta) * sin(theta);
  double cells = 0.5 + 0.5 * cos(3 * theta) * s2 * s2 * cos(4 * phi - 0.6 * time) +
                 0.25 * cos(2 * theta) * sin(5 * r + 0.8 * time);
  cells = cells < 0 ? 0 : (cells > 1 ? 1 : cells);
  const double envelope = pow(sin(pi * fmin(r / 0.95, 1.0)), 0.6);
  double value = 0.85 * core + 0.6 * envelope * shells * cells;
  value = value < 0 ? 0 : (value > 1 ? 1 : value);
  return (float)value;
}

/* f, r, g, b, a: the demo's transfer function. */
static const float star_transfer[9][5] = {
    {0.00f, 0.25f, 0.02f, 0.00f, 0.000f}, {0.10f, 0.49f, 0.08f, 0.01f, 0.000f},
    {0.25f, 0.85f, 0.18f, 0.02f, 0.019f}, {0.30f, 0.88f, 0.25f, 0.04f, 0.025f},
    {0.50f, 1.00f, 0.55f, 0.08f, 0.075f}, {0.60f, 1.00f, 0.68f, 0.23f, 0.100f},
    {0.75f, 1.00f, 0.88f, 0.45f, 0.280f}, {0.85f, 1.00f, 0.93f, 0.65f, 0.400f},
    {1.00f, 1.00f, 1.00f, 0.95f, 0.800f},
};

static void check(kiln_status status, int rank) {
  /* A visualization failure is reported; the solver goes on. */
  if (status != KILN_OK) fprintf(stderr, "c_solver[%d]: kiln: %s\n", rank, kiln_last_error());
}

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank, size;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (argc < 2) {
    if (rank == 0) fprintf(stderr, "usage: c_solver DUMPDIR [--grid N] [--image WxH] [--dumps K] [--team T]\n");
    MPI_Finalize();
    return 2;
  }
  const char* root = argv[1];
  int n = 64, width = 256, height = 256, dumps = 3, team = 1;
  for (int i = 2; i + 1 < argc; i += 2) {
    if (!strcmp(argv[i], "--grid")) n = atoi(argv[i + 1]);
    else if (!strcmp(argv[i], "--image")) sscanf(argv[i + 1], "%dx%d", &width, &height);
    else if (!strcmp(argv[i], "--dumps")) dumps = atoi(argv[i + 1]);
    else if (!strcmp(argv[i], "--team")) team = atoi(argv[i + 1]);
  }

  /* This rank's brick of the n^3 grid on [-1,1]^3, x fastest. */
  int dims[3] = {0, 0, 0};
  MPI_Dims_create(size, 3, dims);
  const int coord[3] = {rank % dims[0], (rank / dims[0]) % dims[1], rank / (dims[0] * dims[1])};
  kiln_brick brick;
  kiln_brick_defaults(&brick);
  brick.id = (uint32_t)rank;
  brick.ghost_width = 1;
  for (int a = 0; a < 3; ++a) {
    const int lo = coord[a] * n / dims[a], hi = (coord[a] + 1) * n / dims[a];
    brick.size[a] = hi - lo;
    brick.cell_origin[a] = lo;
    brick.grid_origin[a] = -1.0;
    brick.cell_size[a] = 2.0 / n;
  }
  const int g = brick.ghost_width;
  const int nx = brick.size[0] + 2 * g, ny = brick.size[1] + 2 * g, nz = brick.size[2] + 2 * g;
  float* cells = malloc(sizeof(float) * (size_t)nx * ny * nz);

  /* The demo's two views: an oblique perspective and an orthographic view from above. */
  kiln_view views[2];
  kiln_view_defaults(&views[0]);
  views[0].id = 0;
  snprintf(views[0].name, sizeof views[0].name, "star");
  const double eye[3] = {1.6, -3.6, 1.5};
  for (int a = 0; a < 3; ++a) views[0].eye[a] = eye[a], views[0].look_at[a] = 0, views[0].up[a] = a == 2;
  views[0].vertical_fov_degrees = 34;
  views[0].width = width;
  views[0].height = height;
  views[0].step = 0.5 * 2.0 / n;
  views[0].opacity_unit_length = 2.0 / n;
  views[1] = views[0];
  views[1].id = 1;
  snprintf(views[1].name, sizeof views[1].name, "star-top");
  views[1].projection = KILN_ORTHOGRAPHIC;
  views[1].eye[0] = 0, views[1].eye[1] = 0, views[1].eye[2] = 3;
  views[1].up[0] = 0, views[1].up[1] = 1, views[1].up[2] = 0;
  views[1].ortho_height = 2.3;

  kiln_session* kiln = NULL;
  check(kiln_open_team(&kiln, root, MPI_Comm_c2f(MPI_COMM_WORLD), team, 0), rank);

  for (int step = 0; step < dumps; ++step) {
    /* "Solve": the field at this time, ghosts included. */
    const double time = 0.4 * step;
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          const double x = -1 + (brick.cell_origin[0] + i - g + 0.5) * brick.cell_size[0];
          const double y = -1 + (brick.cell_origin[1] + j - g + 0.5) * brick.cell_size[1];
          const double z = -1 + (brick.cell_origin[2] + k - g + 0.5) * brick.cell_size[2];
          cells[(size_t)i + (size_t)nx * ((size_t)j + (size_t)ny * k)] = star_value(x, y, z, time);
        }
    /* Visualize: render every view, hand the step to the writer. */
    check(kiln_begin_dump(kiln, (uint64_t)step), rank);
    for (int v = 0; v < 2; ++v)
      check(kiln_render_f32(kiln, &views[v], &brick, cells, 0.0f, 1.0f, 9, &star_transfer[0][0]), rank);
    check(kiln_end_dump(kiln), rank);
  }
  check(kiln_close(kiln), rank);
  /* Every rank's last dump is published: tell `kiln finish --follow` the run is over. */
  MPI_Barrier(MPI_COMM_WORLD);
  if (rank == 0) check(kiln_end_run(root, (uint64_t)(dumps - 1)), rank);
  if (rank == 0) printf("c_solver: %d ranks, %d dump steps written to %s\n", size, dumps, root);
  free(cells);
  MPI_Finalize();
  return 0;
}
