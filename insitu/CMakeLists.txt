# kiln::insitu: the solver rank's session (steps, renderer cache, dump sink)
# and the ghost exchange. Solver side: render + dump only.
kiln_add_library(kiln_insitu kiln::insitu src/session.cpp src/ghost_exchange.cpp)
target_link_libraries(kiln_insitu PUBLIC kiln::render kiln::dump PRIVATE fmt::fmt)

# kiln::insitu_mpi: the ghost exchange over an MPI communicator.
if(KILN_WITH_MPI)
  kiln_add_library(kiln_insitu_mpi kiln::insitu_mpi src/mpi_ghost_exchange.cpp)
  target_link_libraries(kiln_insitu_mpi PUBLIC kiln::insitu MPI::MPI_C PRIVATE fmt::fmt)
  target_compile_definitions(kiln_insitu_mpi PUBLIC OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
endif()
