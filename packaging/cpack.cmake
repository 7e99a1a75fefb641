# Debian packages from CPack (`cpack -G DEB` in the build folder):
#   kiln_VERSION_amd64.deb         the kiln tool (finish, movie, explore, render, ...)
#   kiln-solver_VERSION_amd64.deb  what a solver links: libraries, headers,
#                                  Fortran modules, CMake and pkg-config files
# Separate, so a solver's machine is not made to install OpenImageIO, HDF5,
# netCDF or FFmpeg. Their Depends come from dpkg-shlibdeps.
set(CPACK_PACKAGE_NAME kiln)
set(CPACK_PACKAGE_VENDOR "kiln")
set(CPACK_PACKAGE_CONTACT "kiln developers <kiln@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_GENERATOR DEB)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL tools solver)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_TOOLS_PACKAGE_NAME kiln)
set(CPACK_COMPONENT_TOOLS_DESCRIPTION "kiln: finish, movie and explore tools for in-situ volume rendering dumps")
set(CPACK_DEBIAN_SOLVER_PACKAGE_NAME kiln-solver)
set(CPACK_COMPONENT_SOLVER_DESCRIPTION "kiln: the library a solver links (C API, Fortran module, C++ headers)")
# Building against kiln needs MPI's and the static libraries' headers and pkg-config files.
set(CPACK_DEBIAN_SOLVER_PACKAGE_DEPENDS "pkg-config, libopenmpi-dev, libfmt-dev, liblz4-dev, libzstd-dev, libxxhash-dev, libhwy-dev, libtomlplusplus-dev")
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS_PRIVATE_DIRS ${PROJECT_BINARY_DIR})
include(CPack)
