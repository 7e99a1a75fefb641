add_executable(bench_pipeline bench_pipeline.cpp)
target_link_libraries(bench_pipeline PRIVATE kiln::jobs kiln::finish kiln::render kiln::dump kiln_warnings benchmark::benchmark)
