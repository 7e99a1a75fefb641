# kiln::team: MPI teams gathered to one dump writer each (solver side, MPI builds).
kiln_add_library(kiln_team kiln::team src/team_writer.cpp)
target_link_libraries(kiln_team PUBLIC kiln::dump MPI::MPI_C PRIVATE fmt::fmt)
# C++ code uses MPI's C interface; skip the removed MPI-2 C++ bindings.
target_compile_definitions(kiln_team PUBLIC OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
