# Every kiln option, in one place. An option that is ON and whose dependency
# is missing fails the configure step loudly; nothing is silently dropped.
option(KILN_WITH_OIIO "Image output (PNG, PPM, EXR) through OpenImageIO; needed by finish and the CLI" ON)
option(KILN_WITH_MPI "MPI drivers (teams, finish ranks)" OFF)
option(KILN_WITH_HDF5 "Read solver output from HDF5 files" OFF)
option(KILN_WITH_NETCDF "Read solver output from netCDF files" OFF)
option(KILN_WITH_FFMPEG "Movie encoding through libavcodec/libavformat/libswscale" OFF)
option(KILN_BUILD_TESTS "Build the GoogleTest suites" ${PROJECT_IS_TOP_LEVEL})
option(KILN_BUILD_BENCHMARKS "Build the Google Benchmark programs" ${PROJECT_IS_TOP_LEVEL})
option(KILN_WERROR "Treat compiler warnings as errors" OFF)

if(NOT KILN_WITH_OIIO)
  message(STATUS "kiln: KILN_WITH_OIIO=OFF builds only the solver side (core, dump, render)")
endif()

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

find_program(KILN_CCACHE ccache)
if(KILN_CCACHE)
  set(CMAKE_C_COMPILER_LAUNCHER ${KILN_CCACHE})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${KILN_CCACHE})
endif()
