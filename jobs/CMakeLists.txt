# kiln::jobs: the demo pipeline and job-level helpers; on top of render and finish.
kiln_add_library(kiln_jobs kiln::jobs src/decomposition.cpp src/star_field.cpp src/demo.cpp)
target_link_libraries(kiln_jobs PUBLIC kiln::core kiln::render kiln::finish PRIVATE kiln::dump fmt::fmt OpenMP::OpenMP_CXX)

# The `kiln` command-line tool: one binary, sub-commands.
add_executable(kiln cli/main.cpp)
target_link_libraries(kiln PRIVATE kiln::jobs kiln::finish kiln::dump kiln::render kiln_warnings fmt::fmt CLI11::CLI11)
target_compile_definitions(kiln PRIVATE KILN_VERSION="${PROJECT_VERSION}")
