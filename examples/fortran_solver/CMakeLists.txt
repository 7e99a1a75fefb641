# A Fortran solver's build, against an installed kiln (a Makefile that does
# the same through pkg-config is beside this file):
#   cmake -S examples/fortran_solver -B build-f -DCMAKE_PREFIX_PATH=/opt/kiln && cmake --build build-f
cmake_minimum_required(VERSION 3.20)
project(fortran_solver LANGUAGES Fortran)

find_package(MPI REQUIRED COMPONENTS Fortran)
find_package(kiln 0.1 REQUIRED COMPONENTS mpi fortran)

add_executable(fortran_solver fortran_solver.f90)
target_link_libraries(fortran_solver PRIVATE kiln::fortran MPI::MPI_Fortran)
