# kiln::finish: visibility order, compositing and the finish job.
# Reads dumps and writes images; never links the renderer.
kiln_add_library(kiln_finish kiln::finish
  src/visibility_order.cpp src/composite.cpp src/sphere.cpp src/tiles.cpp
  src/dump_span.cpp src/step_check.cpp src/work_plan.cpp src/item_outputs.cpp src/item_finisher.cpp src/finish_span.cpp)
target_link_libraries(kiln_finish PUBLIC kiln::core kiln::dump PRIVATE kiln::image_io fmt::fmt OpenMP::OpenMP_CXX)
