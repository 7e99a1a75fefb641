# kiln::core: geometry, View, PartialPlane, premultiplied pixels, errors.
# The bottom of the dependency graph: only fmt.
kiln_add_library(kiln_core kiln::core src/geometry.cpp src/view.cpp src/camera_rays.cpp src/atomic_file.cpp src/output_names.cpp src/fault_injection.cpp
  src/module_loader.cpp src/huge_pages.cpp src/whole_numbers.cpp)
target_link_libraries(kiln_core PRIVATE fmt::fmt ${CMAKE_DL_LIBS})
