# kiln::view_files: views TOML and colormap files read at run time (by
# `kiln render`, and by solvers through the C API). toml++ only.
kiln_add_library(kiln_view_files kiln::view_files src/views_file.cpp src/colormap_file.cpp)
target_link_libraries(kiln_view_files PUBLIC kiln::core kiln::render PRIVATE fmt::fmt tomlplusplus::tomlplusplus)
