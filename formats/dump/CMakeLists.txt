# kiln::dump: the dump container. Solver side: core, zlib and fmt only.
kiln_add_library(kiln_dump kiln::dump src/dump.cpp)
target_link_libraries(kiln_dump PUBLIC kiln::core PRIVATE fmt::fmt ZLIB::ZLIB)
