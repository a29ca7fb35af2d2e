# sph::io: case files (JSON) -> scenes, VTK XML particle files and .pvd collections, and the run
# loop that ties them to the solver, and obstacles from mesh files (CGAL). VTK and CGAL are
# implementation details: linked PRIVATE.
# `sph validate dam-break` starts from the shipped case: its text is compiled in (and CMake
# reconfigures when the case changes).
find_package(CGAL 5.5 REQUIRED)
# zlib: check_claims (vtk_io.cpp) inflates compressed cell offsets before VTK trusts them.
find_package(ZLIB REQUIRED)
set(dam_break_json ${PROJECT_SOURCE_DIR}/cases/dam_break.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${dam_break_json})
file(READ ${dam_break_json} SPH_DAM_BREAK_JSON)
configure_file(dam_break_case.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/dam_break_case.cpp @ONLY)
add_library(sph_io STATIC case.cpp mesh_shape.cpp vtk_io.cpp run.cpp surface_io.cpp surface_run.cpp
            validate.cpp tradeoff.cpp checkpoint.cpp ${CMAKE_CURRENT_BINARY_DIR}/dam_break_case.cpp)
add_library(sph::io ALIAS sph_io)
target_link_libraries(sph_io PUBLIC sph::solver sph::surface PRIVATE CGAL::CGAL ZLIB::ZLIB ${VTK_LIBRARIES} nlohmann_json::nlohmann_json sph_warnings)
vtk_module_autoinit(TARGETS sph_io MODULES ${VTK_LIBRARIES})
