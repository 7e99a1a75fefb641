# kiln::movie: webm/mp4/mkv (finish side). The library kiln's programs link
# is light; FFmpeg (libavcodec/libavformat/libswscale and the ~120 shared
# libraries of their codecs) is in the module kiln-movie-ffmpeg.so, loaded
# on the first movie call, so a finish to PNG never loads it.
set(KILN_MOVIE_MODULE_NAME kiln-movie-ffmpeg.so)
kiln_add_library(kiln_movie kiln::movie src/movie.cpp)
target_link_libraries(kiln_movie PUBLIC kiln::core PRIVATE fmt::fmt)
target_compile_definitions(kiln_movie PRIVATE KILN_MOVIE_MODULE_NAME="${KILN_MOVIE_MODULE_NAME}"
  KILN_MOVIE_MODULE_BUILD_PATH="${PROJECT_BINARY_DIR}/bin/${KILN_MOVIE_MODULE_NAME}")

add_library(kiln_movie_ffmpeg MODULE src/ffmpeg_module.cpp)
set_target_properties(kiln_movie_ffmpeg PROPERTIES PREFIX "" OUTPUT_NAME kiln-movie-ffmpeg
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_include_directories(kiln_movie_ffmpeg PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(kiln_movie_ffmpeg PRIVATE kiln::core fmt::fmt PkgConfig::FFMPEG OpenMP::OpenMP_CXX kiln_warnings)
target_link_options(kiln_movie_ffmpeg PRIVATE -Wl,--no-undefined)
target_compile_features(kiln_movie_ffmpeg PRIVATE cxx_std_20)
# Whatever links the movie library can load the module: build it with them.
add_dependencies(kiln_movie kiln_movie_ffmpeg)
