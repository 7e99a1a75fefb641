# kiln::capi: the C API over render + dump (+ MPI teams). What a C or
# Fortran solver links; never HDF5, netCDF, OpenImageIO or FFmpeg.
kiln_add_library(kiln_capi kiln::capi src/kiln_c.cpp)
target_include_directories(kiln_capi PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(kiln_capi PRIVATE kiln::insitu kiln::render kiln::dump kiln::view_files fmt::fmt)
target_compile_definitions(kiln_capi PRIVATE KILN_VERSION="${PROJECT_VERSION}")
if(KILN_WITH_MPI)
  # kiln::capi_mpi: kiln_open_team (teams, ghost exchange over MPI); the
  # rest of the C API needs no MPI.
  target_compile_definitions(kiln_capi PRIVATE KILN_HAVE_MPI=1)
  kiln_add_library(kiln_capi_mpi kiln::capi_mpi src/kiln_team_c.cpp)
  target_link_libraries(kiln_capi_mpi PUBLIC kiln::capi MPI::MPI_C PRIVATE kiln::team kiln::insitu_mpi kiln::insitu fmt::fmt)
endif()
# C and Fortran programs link with their own driver: bring the C++ runtime and OpenMP.
target_link_libraries(kiln_capi INTERFACE stdc++ OpenMP::OpenMP_CXX)

# kiln::fortran: `use kiln` (Fortran 2008, iso_c_binding) over the C API.
if(KILN_BUILD_FORTRAN)
  add_library(kiln_fortran fortran/kiln.f90 fortran/kiln_namelist.f90)
  add_library(kiln::fortran ALIAS kiln_fortran)
  set_target_properties(kiln_fortran PROPERTIES Fortran_MODULE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/modules)
  target_include_directories(kiln_fortran PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/modules>)
  target_link_libraries(kiln_fortran PUBLIC kiln::capi $<$<BOOL:${KILN_WITH_MPI}>:kiln::capi_mpi>)
endif()
