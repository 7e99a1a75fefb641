# Fuzzers need clang's libFuzzer: configure with CXX=clang++ and
# CXXFLAGS="-fsanitize=fuzzer-no-link,address,undefined" (kiln.sh does).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "KILN_BUILD_FUZZERS needs clang (found ${CMAKE_CXX_COMPILER_ID}); configure with CXX=clang++")
endif()
add_executable(dump_reader_fuzz dump_reader_fuzz.cpp)
target_link_libraries(dump_reader_fuzz PRIVATE kiln::dump PkgConfig::XXHASH)
target_link_options(dump_reader_fuzz PRIVATE -fsanitize=fuzzer)
target_include_directories(dump_reader_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/formats/dump/src)  # the decode's test hook
add_executable(dump_fuzz_seeds dump_fuzz_seeds.cpp)
target_link_libraries(dump_fuzz_seeds PRIVATE kiln::dump)
