# kiln::render: bricks, cameras, classification and the renderer plugins.
# Solver side: links kiln::core, fmt and OpenMP, never files or images.
kiln_add_library(kiln_render kiln::render
  src/brick.cpp src/colormap.cpp src/renderer.cpp src/transfer_function.cpp
  plugins/raycast/raycast.cpp)
target_link_libraries(kiln_render PUBLIC kiln::core PRIVATE fmt::fmt OpenMP::OpenMP_CXX)
