# Whole programs: kiln under mpirun and a one-node Slurm cluster, the
# example solvers, the browser explorer, the solver side's link closure.
set(_root_env "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1")
set(_kiln $<TARGET_FILE:kiln>)

find_package(Python3 COMPONENTS Interpreter)

# `kiln bench accuracy` end to end on a tiny grid, on the built-in reference
# scene: every column present, every number finite and in range (PSNR the
# RMSE's, errors falling with the step), accuracy.md matching the CSV.
if(Python3_Interpreter_FOUND)
  add_test(NAME AccuracyBench.WritesItsTableOnATinyGrid
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_accuracy_bench.py ${_kiln})
else()
  add_test(NAME AccuracyBench.WritesItsTableOnATinyGrid
           COMMAND sh -c "d=$(mktemp -d) && \"$0\" bench accuracy --cells 8 --size 12 --repeats 1 --out \"$d\" >/dev/null 2>&1 && n=$(wc -l < \"$d/accuracy.csv\") && rm -rf \"$d\" && [ \"$n\" -eq 135 ]"
                   ${_kiln})
endif()
set_tests_properties(AccuracyBench.WritesItsTableOnATinyGrid PROPERTIES LABELS "unit")

# Arguments no command can act on: refused by name, exit status 2.
add_test(NAME Cli.RefusesArgumentsItCannotActOnByName
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_cli_refusals.sh ${_kiln})
set_tests_properties(Cli.RefusesArgumentsItCannotActOnByName PROPERTIES LABELS "unit")

# The damaged partial that used to vanish, through the kiln tool.
add_test(NAME Reliability.ADamagedPartialFailsItsItemByName
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_damaged_partial.sh ${_kiln})
set_tests_properties(Reliability.ADamagedPartialFailsItsItemByName PROPERTIES LABELS "reliability")

# Crash safety: kiln finish and the dump writers killed (SIGKILL) at many
# points leave only complete files; the rerun finishes the rest.
if(Python3_Interpreter_FOUND)
  add_test(NAME Reliability.KilledRunsLeaveOnlyCompleteFiles
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/crash_test.py ${_kiln})
  set_tests_properties(Reliability.KilledRunsLeaveOnlyCompleteFiles PROPERTIES LABELS "reliability" TIMEOUT 300)
endif()

# The tool stays light: no program links OpenImageIO or FFmpeg (modules),
# the commands run in loops link no MPI, HDF5 or netCDF.
set(_modules)
foreach(_module kiln_image_oiio kiln_movie_ffmpeg)
  if(TARGET ${_module})
    list(APPEND _modules $<TARGET_FILE:${_module}>)
  endif()
endforeach()
add_test(NAME Tool.LightCommandsLinkNoHeavyLibrary
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_light_commands.sh $<TARGET_FILE_DIR:kiln> ${_modules})
set_tests_properties(Tool.LightCommandsLinkNoHeavyLibrary PROPERTIES LABELS "unit")

# The solver side stays light: an in-situ session and a dump writer only.
add_executable(solver_loop solver_side/solver_loop.cpp)
target_link_libraries(solver_loop PRIVATE kiln::insitu kiln::render kiln::dump kiln_warnings)
add_test(NAME SolverSide.LinksOnlyTheLightLibraries
         COMMAND ${CMAKE_COMMAND} -DBINARY=$<TARGET_FILE:solver_loop> -P ${CMAKE_CURRENT_SOURCE_DIR}/solver_side/check_needed.cmake)
add_test(NAME SolverSide.RendersAndWritesADump
         COMMAND sh -c "d=$(mktemp -d) && \"$0\" \"$d\"; rc=$?; rm -rf \"$d\"; exit $rc" $<TARGET_FILE:solver_loop>)
set_tests_properties(SolverSide.LinksOnlyTheLightLibraries SolverSide.RendersAndWritesADump PROPERTIES LABELS "unit")

if(KILN_WITH_MPI)
  # kiln_add_mpi_test(NAME TARGET RANKS...): the gtest program TARGET under
  # mpirun once per rank count, as NAME.RanksN (a minute at most: a hang fails).
  function(kiln_add_mpi_test name target)
    foreach(ranks ${ARGN})
      add_test(NAME ${name}.Ranks${ranks}
               COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${ranks} --oversubscribe ${MPIEXEC_PREFLAGS}
                       $<TARGET_FILE:${target}> ${MPIEXEC_POSTFLAGS})
      set_tests_properties(${name}.Ranks${ranks} PROPERTIES LABELS "mpi" PROCESSORS ${ranks} TIMEOUT 60
        ENVIRONMENT "${_root_env}")
    endforeach()
  endfunction()
  # Team writers at several rank counts (odd ones find bugs).
  add_executable(team_writer_test team_writer_test.cpp)
  target_link_libraries(team_writer_test PRIVATE kiln::team kiln::insitu kiln_warnings fmt::fmt GTest::gtest GTest::gmock)
  kiln_add_mpi_test(TeamDumpWriter team_writer_test 1 3 4)
  # The ghost exchange: slab, pencil and block splits at 1-4 ranks against one brick.
  add_executable(ghost_exchange_test ghost_exchange_test.cpp)
  target_link_libraries(ghost_exchange_test PRIVATE kiln::insitu_mpi kiln_warnings fmt::fmt GTest::gtest GTest::gmock)
  kiln_add_mpi_test(GhostExchange ghost_exchange_test 1 2 3 4)
  # The tool's MPI session: lines gathered whole, summaries reduced.
  add_executable(mpi_session_test mpi_session_test.cpp)
  target_link_libraries(mpi_session_test PRIVATE kiln::jobs MPI::MPI_C kiln_warnings fmt::fmt GTest::gtest GTest::gmock)
  target_compile_definitions(mpi_session_test PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
  kiln_add_mpi_test(MpiSession mpi_session_test 1 3)
  # Team sessions through the C API: refusals agreed on, and a refused render in the exchange.
  add_executable(capi_team_test capi_team_test.cpp)
  target_link_libraries(capi_team_test PRIVATE kiln::capi_mpi kiln::dump kiln_warnings GTest::gtest GTest::gmock)
  target_compile_definitions(capi_team_test PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
  kiln_add_mpi_test(CApiTeam capi_team_test 2 3)
  # One member's encode fails (fault injection): named in the file, no hang.
  add_test(NAME TeamDumpWriter.InjectedMemberFailure
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 3 --oversubscribe -x KILN_FAULT ${MPIEXEC_PREFLAGS}
                   $<TARGET_FILE:team_writer_test> --gtest_filter=*Injected* ${MPIEXEC_POSTFLAGS})
  # The exit code decides (every rank's failures reach it), and a run where
  # the case was skipped (KILN_FAULT unset, one rank) or filtered away fails
  # too: PASS_REGULAR_EXPRESSION would ignore the exit code, so FAIL_ is used.
  set_tests_properties(TeamDumpWriter.InjectedMemberFailure PROPERTIES LABELS "mpi" PROCESSORS 3 TIMEOUT 60
    ENVIRONMENT "${_root_env};KILN_FAULT=team-encode@1"
    FAIL_REGULAR_EXPRESSION "\\[  SKIPPED \\]|Running 0 tests")
  add_test(NAME FinishJobs.UnderMpirunMatchOneProcess
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_mpi_finish.sh ${_kiln} ${MPIEXEC_EXECUTABLE})
  set_tests_properties(FinishJobs.UnderMpirunMatchOneProcess PROPERTIES LABELS "mpi" PROCESSORS 2)
  if(KILN_INSTALL AND KILN_BUILD_FORTRAN)
    # The example solvers build against the installed kiln only (CMake, and
    # a Makefile with pkg-config), run under mpirun and match the demo.
    add_test(NAME Install.SolversBuiltAgainstTheInstalledKilnMatchTheDemo
             COMMAND sh -c "p=$(mktemp -d) && cmake --install \"$0\" --prefix \"$p\" >/dev/null && \"$1\" \"$2\" \"$p\" \"$p/bin/kiln\" \"$3\"; rc=$?; rm -rf \"$p\"; exit $rc"
                     ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/check_installed.sh ${PROJECT_SOURCE_DIR} ${MPIEXEC_EXECUTABLE})
    set_tests_properties(Install.SolversBuiltAgainstTheInstalledKilnMatchTheDemo PROPERTIES LABELS "install;mpi"
      PROCESSORS 2 TIMEOUT 300)
  endif()
  if(KILN_WITH_NETCDF AND KILN_WITH_HDF5)
    add_test(NAME SolverRender.UnderMpirunMatchesOneProcess
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_mpi_render.sh ${_kiln} ${MPIEXEC_EXECUTABLE})
    set_tests_properties(SolverRender.UnderMpirunMatchesOneProcess PROPERTIES LABELS "mpi" PROCESSORS 2)
  endif()
endif()

# A Slurm job array on a slurmctld/slurmd the test starts on localhost
# (skipped only where Slurm is not installed). RUN_SERIAL: fixed ports 6817/6818.
add_test(NAME FinishJobs.SlurmArrayOnALocalClusterMatchesOneProcess
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_slurm_finish.sh ${_kiln})
set_tests_properties(FinishJobs.SlurmArrayOnALocalClusterMatchesOneProcess PROPERTIES
  LABELS "slurm" SKIP_RETURN_CODE 77 RUN_SERIAL ON TIMEOUT 180)

if(KILN_WITH_EXPLORER)
  # The explorer page in headless chromium over WebDriver (skipped only without chromium).
  if(Python3_Interpreter_FOUND)
    add_test(NAME Explorer.InHeadlessChromiumMatchesTheRangeComposite
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/browser_test.py ${_kiln})
    set_tests_properties(Explorer.InHeadlessChromiumMatchesTheRangeComposite PROPERTIES
      LABELS "browser" SKIP_RETURN_CODE 77 TIMEOUT 180)
  endif()
endif()
