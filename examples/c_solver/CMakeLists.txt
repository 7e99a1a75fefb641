# A C solver's build, against an installed kiln:
#   cmake -S examples/c_solver -B build-c -DCMAKE_PREFIX_PATH=/opt/kiln && cmake --build build-c
cmake_minimum_required(VERSION 3.20)
project(c_solver LANGUAGES C)

find_package(MPI REQUIRED COMPONENTS C)
find_package(kiln 0.1 REQUIRED COMPONENTS mpi)

add_executable(c_solver c_solver.c)
target_link_libraries(c_solver PRIVATE kiln::mpi MPI::MPI_C m)
