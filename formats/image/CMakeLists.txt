# kiln::image_io: finished images through OpenImageIO (finish side only).
kiln_add_library(kiln_image_io kiln::image_io src/image_io.cpp)
target_link_libraries(kiln_image_io PUBLIC kiln::core PRIVATE fmt::fmt OpenImageIO::OpenImageIO)
