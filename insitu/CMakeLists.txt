# kiln::insitu: the solver rank's session (steps, renderer cache, dump sink).
# Solver side: render + dump only.
kiln_add_library(kiln_insitu kiln::insitu src/session.cpp)
target_link_libraries(kiln_insitu PUBLIC kiln::render kiln::dump PRIVATE fmt::fmt)
