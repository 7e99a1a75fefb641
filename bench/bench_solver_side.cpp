// SPDX-License-Identifier: Apache-2.0
// What the API-2 conveniences cost a solver per step, against the render
// call they serve, in the same process:
//  1. double cells: the conversion to normalized floats (once per brick and
//     view) and the render of the converted brick, against a float brick;
//  2. the ghost exchange (owned cells only; kiln fills the ghost layer from
//     the neighbours over MPI), against the render of the ghosted brick.
// Each rank owns one brick of an N^3 star, split like MPI_Dims_create does.
// Run: mpirun -np 4 build/bench/bench_solver_side [--cells N] [--image W] [--repeat R]
#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <fmt/format.h>

#include "kiln/insitu/mpi_ghost_exchange.h"
#include "kiln/render/renderer.h"
#include "kiln/scenes/analytic_fields.h"
#include "kiln/scenes/decomposition.h"
#include "kiln/scenes/star_run.h"

namespace {

using namespace kiln;
using Clock = std::chrono::steady_clock;

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Best of `repeat` runs of f, the slowest rank's time each run.
template <class F>
double bestOf(int repeat, F&& f) {
  double best = 1e300;
  for (int r = 0; r < repeat; ++r) {
    MPI_Barrier(MPI_COMM_WORLD);
    const auto t = Clock::now();
    f();
    double mine = since(t), slowest = 0;
    MPI_Allreduce(&mine, &slowest, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
    best = std::min(best, slowest);
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  int n = 128, image = 512, repeat = 5;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--cells") n = std::max(8, std::atoi(argv[i + 1]));
    else if (flag == "--image") image = std::max(16, std::atoi(argv[i + 1]));
    else if (flag == "--repeat") repeat = std::max(1, std::atoi(argv[i + 1]));
  }
  int dims[3] = {0, 0, 0};
  MPI_Dims_create(ranks, 3, dims);
  const scenes::AxisCuts cuts{scenes::evenCuts(n, dims[0]), scenes::evenCuts(n, dims[1]), scenes::evenCuts(n, dims[2])};
  const scenes::BrickExtent extent = scenes::decompose(cuts)[static_cast<std::size_t>(rank)];
  const render::TransferFunction transfer = scenes::StarField::transferFunction();
  const render::GridFrame grid = scenes::unitCubeGrid(n);
  const scenes::SampledBrick ghosted = scenes::sampleBrick(scenes::StarField{0.0}, grid, extent, 1, static_cast<std::uint32_t>(rank), transfer);
  const scenes::SampledBrick owned = scenes::sampleBrick(scenes::StarField{0.0}, grid, extent, 0, static_cast<std::uint32_t>(rank), transfer);
  const View view = scenes::starViews(n, image, image).front();
  const auto renderer = render::createRenderer("raycast");
  const int threads = 1;  // one core per rank, as mpirun binds them

  // 1. Double cells.
  std::vector<double> doubles(ghosted.cells.begin(), ghosted.cells.end());
  render::Brick asDoubles = ghosted.brick;
  asDoubles.cells = render::Float64Cells{doubles.data(), 0.0, 1.0, &transfer};
  const double f32 = bestOf(repeat, [&] { (void)renderer->render(*renderer->prepare(ghosted.brick, view, threads), 0, {threads, nullptr}); });
  const double f64 = bestOf(repeat, [&] { (void)renderer->render(*renderer->prepare(asDoubles, view, threads), 0, {threads, nullptr}); });
  const double prepare32 = bestOf(repeat, [&] { (void)renderer->prepare(ghosted.brick, view, threads); });
  const double prepare64 = bestOf(repeat, [&] { (void)renderer->prepare(asDoubles, view, threads); });

  // 2. The ghost exchange, then the render of what it made.
  const auto exchange = insitu::mpiGhostExchange(MPI_COMM_WORLD);
  std::optional<insitu::GhostedBrick> filled;
  const double exchanged = bestOf(repeat, [&] { filled = exchange->exchange(&owned.brick, 1); });
  const double renderFilled = bestOf(repeat, [&] { (void)renderer->render(*renderer->prepare(filled->brick, view, threads), 0, {threads, nullptr}); });

  if (rank == 0) {
    const double cellsPerRank = static_cast<double>(extent.size[0]) * extent.size[1] * extent.size[2];
    fmt::print("bench_solver_side: {} ranks ({}x{}x{}), {}^3 star, {:.0f} cells per rank, {}x{} image, 1 thread per rank, "
               "best of {}\n",
               ranks, dims[0], dims[1], dims[2], n, cellsPerRank, image, image, repeat);
    fmt::print("  render float cells (prepare + layer)        {:8.2f} ms   1.00x\n", 1e3 * f32);
    fmt::print("  render double cells (converted, then same)  {:8.2f} ms   {:.2f}x\n", 1e3 * f64, f64 / f32);
    fmt::print("    of which the conversion (prepare f64 - f32) {:6.2f} ms   {:.1f}% of the float render\n",
               1e3 * (prepare64 - prepare32), 100 * (prepare64 - prepare32) / f32);
    fmt::print("  ghost exchange of the owned cells (MPI)     {:8.2f} ms   {:.2f}x of the render ({:.1f}%)\n",
               1e3 * exchanged, exchanged / renderFilled, 100 * exchanged / renderFilled);
    fmt::print("  render of the exchanged brick               {:8.2f} ms\n", 1e3 * renderFilled);
  }
  filled.reset();
  MPI_Finalize();
  return 0;
}
