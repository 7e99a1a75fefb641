# kiln::explore: exploration files from dumps, range composites (disjoint
# sparse table), sequence export, and the local web explorer (cpp-httplib).
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/web/explorer.html KILN_EXPLORER_HTML)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/web/explorer.html)
configure_file(src/explorer_page.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/explorer_page.cpp @ONLY)
kiln_add_library(kiln_explore kiln::explore src/range_compositor.cpp src/exploration.cpp src/server.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/explorer_page.cpp)
target_link_libraries(kiln_explore PUBLIC kiln::core kiln::finish kiln::exploration
  PRIVATE kiln::image_io fmt::fmt nlohmann_json::nlohmann_json PkgConfig::HTTPLIB OpenMP::OpenMP_CXX Threads::Threads)
# The query kernels must vectorize (bench_explore measures them).
set_source_files_properties(src/range_compositor.cpp PROPERTIES COMPILE_OPTIONS "-O3")
if(KILN_WITH_FFMPEG)
  target_link_libraries(kiln_explore PRIVATE kiln::movie)
  target_compile_definitions(kiln_explore PRIVATE KILN_HAVE_FFMPEG=1)
endif()
