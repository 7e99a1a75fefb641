add_executable(bench_pipeline bench_pipeline.cpp)
target_link_libraries(bench_pipeline PRIVATE kiln::scenes kiln::finish kiln::render kiln::dump kiln_warnings benchmark::benchmark)
add_executable(bench_dump bench_dump.cpp)
target_link_libraries(bench_dump PRIVATE kiln::scenes kiln::render kiln::dump kiln_warnings fmt::fmt)
if(KILN_WITH_FFMPEG)
  add_executable(bench_movie bench_movie.cpp)
  target_link_libraries(bench_movie PRIVATE kiln::movie kiln_warnings fmt::fmt)
endif()
add_executable(bench_render bench_render.cpp)
target_link_libraries(bench_render PRIVATE kiln::scenes kiln::render kiln_warnings OpenMP::OpenMP_CXX)
add_executable(bench_finish bench_finish.cpp)
target_link_libraries(bench_finish PRIVATE kiln::scenes kiln::finish kiln::dump kiln_warnings fmt::fmt)
if(KILN_WITH_EXPLORER)
  add_executable(bench_explore bench_explore.cpp)
  target_link_libraries(bench_explore PRIVATE kiln::explore kiln::exploration kiln::finish kiln_warnings fmt::fmt
    OpenMP::OpenMP_CXX)
endif()
# The plain-view comparison: the raycast plugin built a second time with no
# optional effect compiled in, registered as "raycast-plain".
add_executable(bench_effects bench_effects.cpp ${PROJECT_SOURCE_DIR}/render/plugins/raycast/raycast.cpp)
target_compile_definitions(bench_effects PRIVATE KILN_RAYCAST_EFFECTS=0 KILN_RAYCAST_NAME="raycast-plain"
  KILN_RAYCAST_REGISTER=registerRaycastPlain)
target_include_directories(bench_effects PRIVATE ${PROJECT_SOURCE_DIR}/render)
target_link_libraries(bench_effects PRIVATE kiln::scenes kiln::render kiln_warnings fmt::fmt OpenMP::OpenMP_CXX)
if(KILN_WITH_MPI)
  # What double cells and the ghost exchange cost a solver per step (mpirun).
  add_executable(bench_solver_side bench_solver_side.cpp)
  target_link_libraries(bench_solver_side PRIVATE kiln::insitu_mpi kiln::scenes kiln::render kiln_warnings fmt::fmt)
endif()
