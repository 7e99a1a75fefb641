# Every find_package, through imported targets only. The solver side
# (kiln::core, kiln::dump, kiln::render) needs only fmt, LZ4, zstd, xxHash and OpenMP.
find_package(fmt CONFIG REQUIRED)
find_package(zstd CONFIG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET GLOBAL libxxhash)  # Debian ships no CMake config for it
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET GLOBAL liblz4)  # dump pixels (Debian's liblz4-dev; no CMake config)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Threads REQUIRED)
find_package(hwy CONFIG REQUIRED)  # the renderer's packet kernels (Debian's libhwy-dev)
find_package(tomlplusplus CONFIG REQUIRED)  # views files (header-only; solver side too)

if(KILN_WITH_OIIO)
  find_package(OpenImageIO CONFIG REQUIRED)  # EXR, in a module loaded on demand
  pkg_check_modules(SPNG REQUIRED IMPORTED_TARGET GLOBAL spng)  # PNG streamed by rows, and read (Debian's libspng-dev)
  pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET GLOBAL libdeflate)  # whole PNGs' zlib streams (libdeflate-dev)
  # Whole PNGs (Debian's liblodepng-dev, which ships no CMake or pkg-config file).
  find_path(LODEPNG_INCLUDE_DIR lodepng.h)
  find_library(LODEPNG_LIBRARY lodepng)
  if(NOT LODEPNG_INCLUDE_DIR OR NOT LODEPNG_LIBRARY)
    message(FATAL_ERROR "lodepng (lodepng.h, liblodepng) not found: install Debian's liblodepng-dev "
      "(./kiln.sh setup does), or configure with -DKILN_WITH_OIIO=OFF to build the solver side alone")
  endif()
  add_library(kiln_lodepng UNKNOWN IMPORTED GLOBAL)
  add_library(kiln::lodepng ALIAS kiln_lodepng)
  set_target_properties(kiln_lodepng PROPERTIES IMPORTED_LOCATION "${LODEPNG_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${LODEPNG_INCLUDE_DIR}")
  find_package(CLI11 CONFIG REQUIRED)
  find_package(nlohmann_json CONFIG REQUIRED)  # scene files
  # Debian 12 packaging bug: OpenImageIOTargets.cmake names /usr/include/opencv4,
  # which libopenimageio-dev does not install. Drop that path.
  foreach(_prop INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES)
    get_target_property(_dirs OpenImageIO::OpenImageIO ${_prop})
    if(_dirs)
      list(FILTER _dirs EXCLUDE REGEX "opencv4")
      set_target_properties(OpenImageIO::OpenImageIO PROPERTIES ${_prop} "${_dirs}")
    endif()
  endforeach()
endif()

if(KILN_WITH_MPI)
  if(KILN_BUILD_FORTRAN)
    find_package(MPI REQUIRED COMPONENTS C CXX Fortran)
  else()
    find_package(MPI REQUIRED COMPONENTS C CXX)
  endif()
endif()
if(KILN_WITH_HDF5)
  set(HDF5_PREFER_PARALLEL OFF)
  find_package(HDF5 REQUIRED COMPONENTS C)
endif()
if(KILN_WITH_NETCDF)
  find_package(netCDF CONFIG REQUIRED)
endif()
if(KILN_WITH_FFMPEG)
  pkg_check_modules(FFMPEG REQUIRED IMPORTED_TARGET GLOBAL libavcodec libavformat libavutil libswscale)
endif()

if(KILN_WITH_EXPLORER AND KILN_WITH_OIIO)
  pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)  # Debian's libcpp-httplib-dev
  find_package(Threads REQUIRED)
endif()

if(KILN_BUILD_TESTS)
  find_package(GTest CONFIG REQUIRED)
  include(GoogleTest)
endif()
if(KILN_BUILD_BENCHMARKS)
  find_package(benchmark CONFIG REQUIRED)
endif()
