# One test binary per library, under the folder that mirrors it; the
# integration folder runs whole programs (MPI, Slurm, the examples, the
# browser). Tests use only the repository and write only to temporary folders.
add_library(kiln_test_support STATIC support/kiln_test.cpp)
target_include_directories(kiln_test_support PUBLIC support)
target_link_libraries(kiln_test_support PUBLIC kiln::core fmt::fmt GTest::gtest GTest::gmock PRIVATE kiln_warnings)

# kiln_add_test(NAME SOURCES ... LIBS ... [LABEL l]): a gtest binary, its cases discovered.
function(kiln_add_test name)
  cmake_parse_arguments(T "" "LABEL" "SOURCES;LIBS" ${ARGN})
  if(NOT T_LABEL)
    set(T_LABEL unit)
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} kiln_test_support kiln_warnings GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${T_LABEL}")
endfunction()

kiln_add_test(core_test SOURCES core/pixel_test.cpp core/view_test.cpp core/half_test.cpp core/camera_rays_test.cpp
  core/atomic_file_test.cpp core/output_names_test.cpp core/whole_numbers_test.cpp LIBS kiln::core)
kiln_add_test(dump_test SOURCES formats/dump/dump_test.cpp formats/dump/dump_writer_test.cpp formats/dump/pixel_codec_test.cpp
  LIBS kiln::dump)
# The codec test reaches the private pixel codec.
target_include_directories(dump_test PRIVATE ${PROJECT_SOURCE_DIR}/formats/dump/src)
kiln_add_test(render_test SOURCES render/raycast_test.cpp render/packet_kernel_test.cpp render/effects_test.cpp render/preintegration_test.cpp render/error_budget_test.cpp
  render/accuracy_test.cpp render/partition_invariance_test.cpp render/grids_test.cpp render/macrocells_test.cpp
  LIBS kiln::render kiln::finish kiln::scenes kiln::dump)
# The empty-space test reaches the raycast plugin's header-only blocks.
target_include_directories(render_test PRIVATE ${PROJECT_SOURCE_DIR}/render)
target_link_libraries(render_test PRIVATE OpenMP::OpenMP_CXX)
kiln_add_test(hard_case_test SOURCES render/hard_cases_test.cpp LIBS kiln::render kiln::finish kiln::scenes LABEL hard)
kiln_add_test(insitu_test SOURCES insitu/session_test.cpp LIBS kiln::insitu kiln::dump kiln::render kiln::scenes)
kiln_add_test(finish_test SOURCES finish/visibility_order_test.cpp finish/finish_span_test.cpp
  finish/composite_tree_test.cpp finish/sphere_assembly_test.cpp finish/damage_sweep_test.cpp
  LIBS kiln::finish kiln::dump kiln::image_io kiln::scenes kiln::render)
kiln_add_test(scenes_test SOURCES scenes/decomposition_test.cpp scenes/reference_scene_test.cpp
  LIBS kiln::scenes nlohmann_json::nlohmann_json)
kiln_add_test(image_io_test SOURCES formats/image/image_io_test.cpp LIBS kiln::image_io fmt::fmt)
# The row packing test reaches the private codecs header.
target_include_directories(image_io_test PRIVATE ${PROJECT_SOURCE_DIR}/formats/image/src)
kiln_add_test(jobs_test SOURCES jobs/follow_test.cpp jobs/plan_rates_test.cpp jobs/shares_test.cpp jobs/slurm_test.cpp
  jobs/progress_test.cpp LIBS kiln::jobs kiln::finish kiln::scenes kiln::dump kiln::image_io)
kiln_add_test(views_file_test SOURCES formats/views/views_file_test.cpp LIBS kiln::view_files)
if(KILN_WITH_FFMPEG)
  kiln_add_test(movie_test SOURCES formats/movie/movie_test.cpp LIBS kiln::movie)
endif()
set(_pipeline_tests)
if(KILN_WITH_FFMPEG)
  list(APPEND _pipeline_tests pipelines/movie_job_test.cpp)
endif()
if(KILN_WITH_NETCDF AND KILN_WITH_HDF5)
  add_library(kiln_test_solver_files STATIC support/solver_files.cpp)
  target_link_libraries(kiln_test_solver_files PUBLIC netCDF::netcdf HDF5::HDF5 PRIVATE kiln_warnings)
  kiln_add_test(solver_io_test SOURCES formats/solver_io/solver_file_test.cpp LIBS kiln::solver_io kiln_test_solver_files)
  list(APPEND _pipeline_tests pipelines/solver_render_test.cpp)
endif()
if(_pipeline_tests)
  kiln_add_test(pipelines_test SOURCES ${_pipeline_tests}
    LIBS kiln::pipelines kiln::scenes kiln::finish kiln::image_io kiln::dump $<TARGET_NAME_IF_EXISTS:kiln_test_solver_files>)
endif()
if(KILN_WITH_EXPLORER)
  kiln_add_test(explore_test SOURCES explore/exploration_test.cpp
    LIBS kiln::explore kiln::exploration kiln::finish kiln::scenes kiln::image_io)
  if(KILN_WITH_FFMPEG)
    target_link_libraries(explore_test PRIVATE kiln::movie)
    target_compile_definitions(explore_test PRIVATE KILN_HAVE_FFMPEG=1)
  endif()
endif()

# The C API from C, the module from Fortran.
add_executable(capi_test api/capi_test.c)
target_link_libraries(capi_test PRIVATE kiln::capi m)
set_target_properties(capi_test PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON)
if(KILN_WITH_MPI)
  target_compile_definitions(capi_test PRIVATE KILN_TEST_HAVE_MPI=1)
endif()
kiln_add_test(capi_render_test SOURCES api/capi_render_test.cpp LIBS kiln::capi kiln::dump)
# Then the dump each wrote is read back by the tool: every record's checksum,
# and the views and partials its calls made (a file that only exists passed).
add_test(NAME CApi.FromC COMMAND sh -c "d=$(mktemp -d) && \"$0\" \"$d\" && \"$1\" dump verify \"$d\" && \"$1\" dump info \"$d\"/dump.000005/rank.000000.kiln | grep -q 'dump 5, writer 0 of 1, 3 views, 3 partials'; rc=$?; rm -rf \"$d\"; exit $rc" $<TARGET_FILE:capi_test> $<TARGET_FILE:kiln>)
set_tests_properties(CApi.FromC PROPERTIES LABELS "unit")
if(KILN_BUILD_FORTRAN)
  add_executable(fortran_api_test api/fortran_api_test.f90)
  target_link_libraries(fortran_api_test PRIVATE kiln::fortran)
  add_test(NAME FortranApi.FromFortran
           COMMAND sh -c "d=$(mktemp -d) && \"$0\" \"$d\" && \"$1\" dump verify \"$d\" && \"$1\" dump info \"$d\"/dump.000003/rank.000000.kiln | grep -q 'dump 3, writer 0 of 1, 7 views, 7 partials'; rc=$?; rm -rf \"$d\"; exit $rc" $<TARGET_FILE:fortran_api_test> $<TARGET_FILE:kiln>)
  set_tests_properties(FortranApi.FromFortran PROPERTIES LABELS "unit")
endif()

add_subdirectory(integration)
