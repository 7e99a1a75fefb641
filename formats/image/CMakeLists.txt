# kiln::image_io: finished images (finish side only). PNG through lodepng and
# libdeflate (whole images) or libspng (rows in bands; reading), and
# PPM here; EXR (and reading any other format) through OpenImageIO in the
# module kiln-image-oiio.so, loaded on first use: OpenImageIO pulls some 260
# shared libraries (OpenCV, GStreamer, DCMTK, ...), 0.2 s and 130 MB per
# process, which a `kiln compare` of two PNGs or a finish to PNG never pays.
set(KILN_IMAGE_MODULE_NAME kiln-image-oiio.so)
kiln_add_library(kiln_image_io kiln::image_io src/image_io.cpp src/png_codec.cpp src/ppm_codec.cpp src/row_pack.cpp
  src/module_codec.cpp)
target_link_libraries(kiln_image_io PUBLIC kiln::core PRIVATE fmt::fmt PkgConfig::SPNG PkgConfig::LIBDEFLATE kiln::lodepng
  ${CMAKE_DL_LIBS})
target_compile_definitions(kiln_image_io PRIVATE KILN_IMAGE_MODULE_NAME="${KILN_IMAGE_MODULE_NAME}"
  KILN_IMAGE_MODULE_BUILD_PATH="${PROJECT_BINARY_DIR}/bin/${KILN_IMAGE_MODULE_NAME}")

add_library(kiln_image_oiio MODULE src/oiio_module.cpp)
set_target_properties(kiln_image_oiio PROPERTIES PREFIX "" OUTPUT_NAME kiln-image-oiio
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(kiln_image_oiio PRIVATE OpenImageIO::OpenImageIO kiln_warnings)
target_compile_features(kiln_image_oiio PRIVATE cxx_std_20)
# Whatever links the image library can load the module: build it with them.
add_dependencies(kiln_image_io kiln_image_oiio)
