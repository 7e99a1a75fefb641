# SPDX-License-Identifier: Apache-2.0
cmake_minimum_required(VERSION 3.25)
project(kiln VERSION 0.1.0 DESCRIPTION "In-situ volume rendering of Cartesian-grid simulations" LANGUAGES C CXX)

include(cmake/options.cmake)
if(KILN_BUILD_FORTRAN)
  enable_language(Fortran)  # fails loudly without a Fortran compiler; -DKILN_BUILD_FORTRAN=OFF to skip
endif()
include(cmake/dependencies.cmake)
include(cmake/warnings.cmake)

# Bottom layer: types shared by the solver side and the finish side.
add_subdirectory(core)
# Dump container (solver side, light) and image writers (finish side, OpenImageIO).
add_subdirectory(formats)
# Renderer and its plugins; finish never links it.
add_subdirectory(render)
# The solver rank's session: render calls into a dump sink.
add_subdirectory(insitu)
# The C and Fortran interfaces a solver links.
add_subdirectory(api)
if(KILN_WITH_OIIO)
  # Visibility order, compositing and the finish job; knows nothing of the solver.
  add_subdirectory(finish)
  # Shell exploration files and the web explorer, on top of finish.
  if(KILN_WITH_EXPLORER)
    add_subdirectory(explore)
  endif()
  # Stand-ins for solver data: decompositions, analytic fields, the reference scene.
  add_subdirectory(scenes)
  # How work runs on clusters: MPI, shares, Slurm, plans, follow.
  add_subdirectory(jobs)
  # Whole runs: the demo, solver output, the reference scene, movies.
  add_subdirectory(pipelines)
  # The accuracy sweep.
  add_subdirectory(evaluation)
  # The `kiln` tool: one program per sub-command.
  add_subdirectory(cli)
endif()

# Install rules, kilnConfig.cmake, pkg-config files, Debian packages.
if(KILN_INSTALL)
  include(cmake/install.cmake)
  include(packaging/cpack.cmake)
endif()
if(KILN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(KILN_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
if(KILN_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
