# kiln::scenes: stand-ins for solver data that need no files: brick
# decompositions, analytic fields (the demo's star, the reference scene's
# volumes), the reference-scene loader (the scene built in), and the star
# run that writes dumps as solver ranks would.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/reference/scene.json KILN_SCENE_JSON)
configure_file(src/builtin_scene.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/builtin_scene.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS reference/scene.json)
kiln_add_library(kiln_scenes kiln::scenes src/decomposition.cpp src/analytic_fields.cpp src/reference_scene.cpp src/star_run.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/builtin_scene.cpp)
target_link_libraries(kiln_scenes PUBLIC kiln::core kiln::render PRIVATE kiln::insitu kiln::dump fmt::fmt nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX)
