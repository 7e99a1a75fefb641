# kiln::pipelines: whole runs built from the components: the demo, solver
# output rendered as solver ranks would (`kiln render`), the reference scene,
# movies of finished frames.
kiln_add_library(kiln_pipelines kiln::pipelines src/demo.cpp src/scene_render.cpp)
target_link_libraries(kiln_pipelines PUBLIC kiln::core kiln::finish kiln::scenes
  PRIVATE kiln::insitu kiln::render kiln::dump kiln::image_io kiln::jobs fmt::fmt)
if(KILN_WITH_NETCDF AND KILN_WITH_HDF5)
  target_sources(kiln_pipelines PRIVATE src/solver_render.cpp)
  target_link_libraries(kiln_pipelines PUBLIC kiln::solver_io PRIVATE kiln::view_files)
endif()
if(KILN_WITH_FFMPEG)
  target_sources(kiln_pipelines PRIVATE src/movie_job.cpp)
  target_link_libraries(kiln_pipelines PUBLIC kiln::movie)
endif()
