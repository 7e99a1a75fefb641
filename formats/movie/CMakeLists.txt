# kiln::movie: webm/mp4/mkv through libavcodec/libavformat/libswscale (finish side).
kiln_add_library(kiln_movie kiln::movie src/movie.cpp)
target_link_libraries(kiln_movie PUBLIC kiln::core PRIVATE fmt::fmt PkgConfig::FFMPEG OpenMP::OpenMP_CXX)
