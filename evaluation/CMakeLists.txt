# kiln::evaluation: `kiln bench accuracy`, what each accuracy knob costs
# against a converged render of the reference scene.
kiln_add_library(kiln_evaluation kiln::evaluation src/accuracy.cpp)
target_link_libraries(kiln_evaluation PUBLIC kiln::core PRIVATE kiln::scenes kiln::render kiln::dump kiln::finish fmt::fmt OpenMP::OpenMP_CXX)
