# Example solvers: MPI programs that link kiln as a solver would.
add_executable(c_solver c_solver.c)
target_link_libraries(c_solver PRIVATE kiln::capi MPI::MPI_C m)
if(KILN_BUILD_FORTRAN)
  add_executable(fortran_solver fortran_solver.f90)
  target_link_libraries(fortran_solver PRIVATE kiln::fortran MPI::MPI_Fortran)
endif()
