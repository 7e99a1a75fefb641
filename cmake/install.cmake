# What `cmake --install` and CPack put on a machine, for a solver to find
# kiln from its own build (CMake: find_package(kiln); Makefiles: pkg-config).
#
#   include/kiln.h, include/kiln/...        the C API; the solver-side C++ headers
#   lib/libkiln.{so.0,a}                    core, dump, render, insitu, views, C API
#   lib/libkiln_mpi.{so.0,a}                kiln_open_team: teams, ghost exchange (MPI)
#   lib/libkiln_fortran.{so.0,a}            `use kiln`, `use kiln_namelist`
#   include/kiln/fortran/<ID>-<major>/      their .mod files, per compiler (GNU-12)
#   lib/cmake/kiln/, lib/pkgconfig/         kilnConfig.cmake; kiln.pc, kiln-mpi.pc, kiln-fortran.pc
#   bin/kiln, libexec/kiln/kiln-*           the tool (finish side)
#
# The installed libraries are made of the component libraries' objects, so
# the build compiles everything once. Two install components: "solver"
# (libraries, headers, config files) and "tools" (the kiln tool), packaged
# as kiln-solver and kiln by CPack (packaging/cpack.cmake).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(KILN_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/kiln)
set(KILN_FORTRAN_MODULE_SUBDIR kiln/fortran)
if(KILN_BUILD_FORTRAN)
  string(REGEX MATCH "^[0-9]+" _fc_major "${CMAKE_Fortran_COMPILER_VERSION}")
  set(KILN_FORTRAN_MODULE_SUBDIR kiln/fortran/${CMAKE_Fortran_COMPILER_ID}-${_fc_major})
endif()

# kiln_installed_library(NAME OUTPUT COMPONENT_TARGETS... [LINK libs...]):
# NAME_shared and NAME_static from the objects of the component targets.
function(kiln_installed_library name output)
  cmake_parse_arguments(L "" "" "OBJECTS;LINK;INTERFACE" ${ARGN})
  set(_objects)
  foreach(_t ${L_OBJECTS})
    list(APPEND _objects $<TARGET_OBJECTS:${_t}>)
  endforeach()
  add_library(${name}_shared SHARED ${_objects})
  add_library(${name}_static STATIC ${_objects})
  set_target_properties(${name}_shared PROPERTIES OUTPUT_NAME ${output} EXPORT_NAME ${L_INTERFACE}
    VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR} LINKER_LANGUAGE CXX
    LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib
    # Finds its sibling kiln libraries wherever the prefix is.
    INSTALL_RPATH "$ORIGIN")
  set_target_properties(${name}_static PROPERTIES OUTPUT_NAME ${output} EXPORT_NAME ${L_INTERFACE}_static
    LINKER_LANGUAGE CXX ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
  target_link_libraries(${name}_shared PRIVATE ${L_LINK})
  # Every symbol resolved when the library is made, not in a solver's link.
  target_link_options(${name}_shared PRIVATE LINKER:--no-undefined)
  target_link_libraries(${name}_static INTERFACE ${L_LINK})
  foreach(_kind shared static)
    target_include_directories(${name}_${_kind} INTERFACE $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  endforeach()
endfunction()

set(_kiln_link fmt::fmt PkgConfig::LZ4 zstd::libzstd_shared PkgConfig::XXHASH OpenMP::OpenMP_CXX hwy::hwy tomlplusplus::tomlplusplus
  Threads::Threads)
kiln_installed_library(kiln_installed kiln INTERFACE kiln
  OBJECTS kiln_core kiln_dump kiln_render kiln_insitu kiln_view_files kiln_capi LINK ${_kiln_link})
set(_installed kiln_installed_shared kiln_installed_static)
if(KILN_WITH_MPI)
  kiln_installed_library(kiln_mpi_installed kiln_mpi INTERFACE mpi
    OBJECTS kiln_team kiln_insitu_mpi kiln_capi_mpi LINK ${_kiln_link} MPI::MPI_C)
  target_link_libraries(kiln_mpi_installed_shared PUBLIC kiln_installed_shared)
  target_link_libraries(kiln_mpi_installed_static INTERFACE kiln_installed_static)
  list(APPEND _installed kiln_mpi_installed_shared kiln_mpi_installed_static)
endif()
if(KILN_BUILD_FORTRAN)
  kiln_installed_library(kiln_fortran_installed kiln_fortran INTERFACE fortran OBJECTS kiln_fortran)
  set_target_properties(kiln_fortran_installed_shared kiln_fortran_installed_static PROPERTIES LINKER_LANGUAGE Fortran)
  foreach(_kind shared static)
    if(KILN_WITH_MPI)
      target_link_libraries(kiln_fortran_installed_${_kind} INTERFACE kiln_mpi_installed_${_kind})
    endif()
    target_link_libraries(kiln_fortran_installed_${_kind} INTERFACE kiln_installed_${_kind})
    target_include_directories(kiln_fortran_installed_${_kind} INTERFACE
      $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/${KILN_FORTRAN_MODULE_SUBDIR}>)
  endforeach()
  # The shared module library needs the C API's libraries itself.
  target_link_libraries(kiln_fortran_installed_shared PRIVATE kiln_installed_shared
    $<$<BOOL:${KILN_WITH_MPI}>:kiln_mpi_installed_shared>)
  list(APPEND _installed kiln_fortran_installed_shared kiln_fortran_installed_static)
endif()

install(TARGETS ${_installed} EXPORT kilnTargets COMPONENT solver
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} NAMELINK_COMPONENT solver
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(EXPORT kilnTargets NAMESPACE kiln:: DESTINATION ${KILN_CMAKE_DIR} COMPONENT solver)

# Headers: the C API, and the solver side's C++ (core, dump, render, insitu, views; team with MPI).
install(FILES api/include/kiln.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT solver)
set(_header_dirs core/include formats/dump/include render/include insitu/include formats/views/include)
if(KILN_WITH_MPI)
  list(APPEND _header_dirs formats/team/include)
else()
  set(_exclude_mpi PATTERN mpi_ghost_exchange.h EXCLUDE)
endif()
foreach(_dir ${_header_dirs})
  install(DIRECTORY ${_dir}/kiln DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT solver
    FILES_MATCHING PATTERN "*.h" ${_exclude_mpi})
endforeach()
if(KILN_BUILD_FORTRAN)
  install(FILES ${PROJECT_BINARY_DIR}/api/modules/kiln.mod ${PROJECT_BINARY_DIR}/api/modules/kiln_namelist.mod
    DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/${KILN_FORTRAN_MODULE_SUBDIR} COMPONENT solver)
endif()

# kilnConfig.cmake and kilnConfigVersion.cmake.
configure_package_config_file(packaging/kilnConfig.cmake.in ${PROJECT_BINARY_DIR}/packaging/kilnConfig.cmake
  INSTALL_DESTINATION ${KILN_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/packaging/kilnConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${PROJECT_BINARY_DIR}/packaging/kilnConfig.cmake ${PROJECT_BINARY_DIR}/packaging/kilnConfigVersion.cmake
  DESTINATION ${KILN_CMAKE_DIR} COMPONENT solver)

# pkg-config files, relocatable (prefix from their own place).
set(KILN_PC_MPI_LIBS "")
if(KILN_WITH_MPI)
  foreach(_lib ${MPI_C_LIBRARIES})
    string(APPEND KILN_PC_MPI_LIBS " ${_lib}")
  endforeach()
endif()
set(KILN_PC_FORTRAN_REQUIRES "kiln")
if(KILN_WITH_MPI)
  set(KILN_PC_FORTRAN_REQUIRES "kiln-mpi kiln")
endif()
foreach(_pc kiln kiln-mpi kiln-fortran)
  if((_pc STREQUAL "kiln-mpi" AND NOT KILN_WITH_MPI) OR (_pc STREQUAL "kiln-fortran" AND NOT KILN_BUILD_FORTRAN))
    continue()
  endif()
  configure_file(packaging/${_pc}.pc.in ${PROJECT_BINARY_DIR}/packaging/${_pc}.pc @ONLY)
  install(FILES ${PROJECT_BINARY_DIR}/packaging/${_pc}.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig COMPONENT solver)
endforeach()

# The tool: the front end in bin, the programs it runs in libexec/kiln.
if(TARGET kiln)
  install(TARGETS kiln RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT tools)
  get_property(_commands GLOBAL PROPERTY KILN_COMMANDS)
  install(TARGETS ${_commands} RUNTIME DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/kiln COMPONENT tools)
  # The OpenImageIO module, beside the programs that load it.
  install(TARGETS kiln_image_oiio LIBRARY DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/kiln COMPONENT tools)
  if(TARGET kiln_movie_ffmpeg)
    install(TARGETS kiln_movie_ffmpeg LIBRARY DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/kiln COMPONENT tools)
  endif()
endif()
