# kiln::dump: the dump container and the solver-side writer. Solver side:
# core, LZ4, zstd, xxHash and fmt only.
kiln_add_library(kiln_dump kiln::dump
  src/record_framing.cpp src/view_record.cpp src/partial_record.cpp src/pixel_codec.cpp
  src/dump_file.cpp src/dump_reader.cpp src/dump_folder.cpp src/dump_writer.cpp)
target_link_libraries(kiln_dump PUBLIC kiln::core PRIVATE fmt::fmt PkgConfig::LZ4 zstd::libzstd_shared PkgConfig::XXHASH)
target_link_libraries(kiln_dump PRIVATE Threads::Threads)
