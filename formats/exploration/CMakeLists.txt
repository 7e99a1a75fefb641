# kiln::exploration: shell-sequence exploration files (HDF5).
kiln_add_library(kiln_exploration kiln::exploration src/exploration_file.cpp)
target_link_libraries(kiln_exploration PUBLIC kiln::core PRIVATE kiln::dump HDF5::HDF5 fmt::fmt)
