# kiln::dump: the dump container. Solver side: core, zstd, xxHash and fmt only.
kiln_add_library(kiln_dump kiln::dump src/dump.cpp src/dump_writer.cpp src/pixel_codec.cpp)
target_link_libraries(kiln_dump PUBLIC kiln::core PRIVATE fmt::fmt zstd::libzstd_shared PkgConfig::XXHASH)
find_package(Threads REQUIRED)
target_link_libraries(kiln_dump PUBLIC Threads::Threads)
