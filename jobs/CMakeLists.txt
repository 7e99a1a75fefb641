# kiln::jobs: how finish work runs on clusters: the MPI session, shares of a
# span (MPI ranks x Slurm array tasks), Slurm scripts, `kiln jobs plan`,
# following a running simulation, progress bars.
kiln_add_library(kiln_jobs kiln::jobs src/mpi_session.cpp src/shares.cpp src/slurm.cpp src/job_plan.cpp src/follow.cpp
  src/progress.cpp)
target_link_libraries(kiln_jobs PUBLIC kiln::core kiln::finish PRIVATE kiln::dump kiln::image_io fmt::fmt tomlplusplus::tomlplusplus
  OpenMP::OpenMP_CXX)
if(KILN_WITH_MPI)
  target_link_libraries(kiln_jobs PRIVATE MPI::MPI_C)
  target_compile_definitions(kiln_jobs PRIVATE KILN_HAVE_MPI=1 OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
endif()
