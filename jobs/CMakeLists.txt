# kiln::jobs: the demo pipeline and job-level helpers; on top of render and finish.
kiln_add_library(kiln_jobs kiln::jobs src/decomposition.cpp src/analytic_fields.cpp src/demo.cpp src/features.cpp src/reference_scene.cpp)
target_link_libraries(kiln_jobs PUBLIC kiln::core kiln::render kiln::finish
  PRIVATE kiln::dump kiln::image_io fmt::fmt OpenMP::OpenMP_CXX zstd::libzstd_shared PkgConfig::XXHASH
  nlohmann_json::nlohmann_json)
# Optional libraries: only `kiln features` uses them so far; later components
# (solver-output readers, MPI drivers, movies) get targets of their own.
foreach(_dep MPI HDF5 NETCDF FFMPEG)
  if(KILN_WITH_${_dep})
    target_compile_definitions(kiln_jobs PRIVATE KILN_HAVE_${_dep}=1)
  endif()
endforeach()
if(KILN_WITH_MPI)
  target_link_libraries(kiln_jobs PRIVATE MPI::MPI_CXX)
endif()
if(KILN_WITH_HDF5)
  target_link_libraries(kiln_jobs PRIVATE HDF5::HDF5)
endif()
if(KILN_WITH_NETCDF)
  target_link_libraries(kiln_jobs PRIVATE netCDF::netcdf)
endif()
if(KILN_WITH_FFMPEG)
  target_sources(kiln_jobs PRIVATE src/movie_job.cpp)
  target_link_libraries(kiln_jobs PUBLIC kiln::movie PRIVATE PkgConfig::FFMPEG)
endif()

# The `kiln` command-line tool: one binary, sub-commands.
add_executable(kiln cli/main.cpp)
target_link_libraries(kiln PRIVATE kiln::jobs kiln::finish kiln::dump kiln::image_io kiln::render kiln_warnings fmt::fmt CLI11::CLI11)
target_compile_definitions(kiln PRIVATE KILN_VERSION="${PROJECT_VERSION}")
if(KILN_WITH_FFMPEG)
  target_compile_definitions(kiln PRIVATE KILN_HAVE_FFMPEG=1)
endif()
