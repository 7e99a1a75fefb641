add_subdirectory(dump)
if(KILN_WITH_OIIO)
  add_subdirectory(image)
endif()
