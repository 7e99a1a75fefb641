# kiln::render: bricks, classification, the sample-lattice contract and the
# renderer plugins. Solver side: links kiln::core, fmt, OpenMP and Highway,
# never files or images.
kiln_add_library(kiln_render kiln::render
  src/brick.cpp src/colormap.cpp src/renderer.cpp src/sample_lattice.cpp src/transfer_function.cpp
  plugins/raycast/raycast.cpp plugins/raycast/packet_kernel.cpp plugins/raycast/preintegration.cpp
  plugins/raycast/macrocells.cpp)
target_include_directories(kiln_render PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(kiln_render PUBLIC kiln::core PRIVATE fmt::fmt OpenMP::OpenMP_CXX hwy::hwy)
# The targets the packet kernels are compiled for: AVX3_DL and SSSE3 add
# nothing to AVX3 and SSE4 here but build time.
set_source_files_properties(plugins/raycast/packet_kernel.cpp PROPERTIES
  COMPILE_DEFINITIONS "HWY_DISABLED_TARGETS=(HWY_AVX3_DL|HWY_SSSE3)")
