add_executable(bench_pipeline bench_pipeline.cpp)
target_link_libraries(bench_pipeline PRIVATE kiln::jobs kiln::finish kiln::render kiln::dump kiln_warnings benchmark::benchmark)
add_executable(bench_dump bench_dump.cpp)
target_link_libraries(bench_dump PRIVATE kiln::jobs kiln::render kiln::dump kiln_warnings fmt::fmt)
