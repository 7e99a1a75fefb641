# One test binary per component; tests run in temporary folders only.
function(kiln_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} kiln_warnings fmt::fmt GTest::gtest_main GTest::gmock)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "unit")
endfunction()

kiln_add_test(core_test SOURCES core/pixel_test.cpp core/view_test.cpp core/half_test.cpp core/camera_rays_test.cpp LIBS kiln::core)
kiln_add_test(render_test SOURCES render/raycast_test.cpp LIBS kiln::render)
kiln_add_test(dump_test SOURCES formats/dump_test.cpp formats/dump_writer_test.cpp LIBS kiln::dump)
if(KILN_WITH_FFMPEG)
  kiln_add_test(movie_test SOURCES formats/movie_test.cpp jobs/movie_job_test.cpp
    LIBS kiln::movie kiln::jobs kiln::finish kiln::image_io)
endif()
if(KILN_WITH_NETCDF AND KILN_WITH_HDF5)
  kiln_add_test(solver_io_test SOURCES jobs/solver_render_test.cpp
    LIBS kiln::jobs kiln::solver_io kiln::image_io kiln::dump netCDF::netcdf HDF5::HDF5)
endif()
kiln_add_test(finish_test SOURCES finish/visibility_order_test.cpp finish/finish_span_test.cpp
  finish/composite_tree_test.cpp finish/follow_test.cpp
  LIBS kiln::finish kiln::dump kiln::image_io kiln::jobs)
kiln_add_test(pipeline_test SOURCES jobs/partition_invariance_test.cpp jobs/decomposition_test.cpp
  render/accuracy_test.cpp render/effects_test.cpp jobs/sphere_assembly_test.cpp LIBS kiln::jobs kiln::finish kiln::render kiln::dump)
# ../shared (read-only) holds the reference scene; tests that need it skip without it.
target_compile_definitions(pipeline_test PRIVATE KILN_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")

if(KILN_WITH_EXPLORER)
  kiln_add_test(explore_test SOURCES explore/exploration_test.cpp
    LIBS kiln::explore kiln::exploration kiln::finish kiln::jobs kiln::image_io)
  if(KILN_WITH_FFMPEG)
    target_link_libraries(explore_test PRIVATE kiln::movie)
    target_compile_definitions(explore_test PRIVATE KILN_HAVE_FFMPEG=1)
  endif()
  # The explorer page in headless chromium over WebDriver (skipped without it).
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND)
    add_test(NAME Explorer.InHeadlessChromiumMatchesTheRangeComposite
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/explore/browser_test.py $<TARGET_FILE:kiln>)
    set_tests_properties(Explorer.InHeadlessChromiumMatchesTheRangeComposite PROPERTIES
      LABELS "browser" SKIP_RETURN_CODE 77 TIMEOUT 180)
  endif()
endif()

# Hard numerical cases, labelled so `ctest -L hard` runs them alone.
add_executable(hard_case_test render/hard_cases_test.cpp)
target_link_libraries(hard_case_test PRIVATE kiln::render kiln::finish kiln::jobs kiln_warnings fmt::fmt GTest::gtest_main
  GTest::gmock)
target_include_directories(hard_case_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
gtest_discover_tests(hard_case_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "hard")

# `kiln bench accuracy` end to end on a tiny grid (the reference scene lives in ../shared).
add_test(NAME AccuracyBench.WritesItsTableOnATinyGrid
         COMMAND sh -c "[ -f \"$1\" ] || { echo 'skip: no reference scene'; exit 77; }; d=$(mktemp -d) && \"$0\" bench accuracy --scene \"$1\" --cells 8 --size 12 --repeats 1 --out \"$d\" >/dev/null 2>&1 && n=$(wc -l < \"$d/accuracy.csv\") && rm -rf \"$d\" && [ \"$n\" -eq 53 ]"
                 $<TARGET_FILE:kiln> ${PROJECT_SOURCE_DIR}/../shared/bench/scene.json)
set_tests_properties(AccuracyBench.WritesItsTableOnATinyGrid PROPERTIES LABELS "unit" SKIP_RETURN_CODE 77)

# The solver side stays light: render + dump only.
add_executable(solver_loop solver_side/solver_loop.cpp)
target_link_libraries(solver_loop PRIVATE kiln::render kiln::dump kiln_warnings)
add_test(NAME SolverSide.LinksOnlyTheLightLibraries
         COMMAND ${CMAKE_COMMAND} -DBINARY=$<TARGET_FILE:solver_loop> -P ${CMAKE_CURRENT_SOURCE_DIR}/solver_side/check_needed.cmake)
add_test(NAME SolverSide.RendersAndWritesADump
         COMMAND sh -c "d=$(mktemp -d) && \"$0\" \"$d\"; rc=$?; rm -rf \"$d\"; exit $rc" $<TARGET_FILE:solver_loop>)
set_tests_properties(SolverSide.LinksOnlyTheLightLibraries SolverSide.RendersAndWritesADump PROPERTIES LABELS "unit")

# MPI: one binary run at several rank counts (odd ones find bugs).
if(KILN_WITH_MPI)
  add_executable(team_writer_test mpi/team_writer_test.cpp)
  target_link_libraries(team_writer_test PRIVATE kiln::team kiln_warnings fmt::fmt GTest::gtest)
  foreach(ranks 1 3 4)
    add_test(NAME TeamDumpWriter.Ranks${ranks}
             COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${ranks} --oversubscribe ${MPIEXEC_PREFLAGS}
                     $<TARGET_FILE:team_writer_test> ${MPIEXEC_POSTFLAGS})
    set_tests_properties(TeamDumpWriter.Ranks${ranks} PROPERTIES LABELS "mpi" PROCESSORS ${ranks}
      ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1")
  endforeach()
endif()

# The example solvers (C and Fortran, MPI) against the demo's images.
if(KILN_BUILD_EXAMPLES AND KILN_WITH_MPI)
  if(KILN_BUILD_FORTRAN)
    set(_fortran_solver $<TARGET_FILE:fortran_solver>)
  else()
    set(_fortran_solver none)
  endif()
  add_test(NAME Examples.SolversUnderMpirunMatchTheDemo
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/examples/check_examples.sh $<TARGET_FILE:kiln>
                   $<TARGET_FILE:c_solver> ${_fortran_solver} ${MPIEXEC_EXECUTABLE})
  set_tests_properties(Examples.SolversUnderMpirunMatchTheDemo PROPERTIES LABELS "mpi" PROCESSORS 2)
endif()

# Finish jobs split across MPI ranks, and as a Slurm job array on a
# slurmctld/slurmd the test starts on localhost (skipped where Slurm is absent).
if(KILN_WITH_MPI)
  add_test(NAME FinishJobs.UnderMpirunMatchOneProcess
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/examples/check_mpi_finish.sh $<TARGET_FILE:kiln> ${MPIEXEC_EXECUTABLE})
  set_tests_properties(FinishJobs.UnderMpirunMatchOneProcess PROPERTIES LABELS "mpi" PROCESSORS 2)
endif()
add_test(NAME FinishJobs.SlurmArrayOnALocalClusterMatchesOneProcess
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/examples/check_slurm_finish.sh $<TARGET_FILE:kiln>)
# RUN_SERIAL: the cluster uses fixed ports 6817/6818.
set_tests_properties(FinishJobs.SlurmArrayOnALocalClusterMatchesOneProcess PROPERTIES
  LABELS "slurm" SKIP_RETURN_CODE 77 RUN_SERIAL ON TIMEOUT 180)

# The C API from C.
add_executable(capi_test capi/capi_test.c)
target_link_libraries(capi_test PRIVATE kiln::capi m)
set_target_properties(capi_test PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON)
if(KILN_WITH_MPI)
  target_compile_definitions(capi_test PRIVATE KILN_TEST_HAVE_MPI=1)
endif()
add_test(NAME CApi.FromC COMMAND sh -c "d=$(mktemp -d) && \"$0\" \"$d\"; rc=$?; rm -rf \"$d\"; exit $rc" $<TARGET_FILE:capi_test>)
set_tests_properties(CApi.FromC PROPERTIES LABELS "unit")
if(KILN_BUILD_FORTRAN)
  add_executable(fortran_api_test capi/fortran_api_test.f90)
  target_link_libraries(fortran_api_test PRIVATE kiln::fortran)
  add_test(NAME FortranApi.FromFortran
           COMMAND sh -c "d=$(mktemp -d) && \"$0\" \"$d\"; rc=$?; rm -rf \"$d\"; exit $rc" $<TARGET_FILE:fortran_api_test>)
  set_tests_properties(FortranApi.FromFortran PROPERTIES LABELS "unit")
endif()
if(KILN_WITH_MPI AND KILN_WITH_NETCDF AND KILN_WITH_HDF5)
  add_test(NAME SolverRender.UnderMpirunMatchesOneProcess
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/examples/check_mpi_render.sh $<TARGET_FILE:kiln> ${MPIEXEC_EXECUTABLE})
  set_tests_properties(SolverRender.UnderMpirunMatchesOneProcess PROPERTIES LABELS "mpi" PROCESSORS 2)
endif()
