# sph::io: case files (JSON) -> scenes, VTK XML particle files and .pvd collections, and the run
# loop that ties them to the solver, and obstacles from mesh files (CGAL). VTK and CGAL are
# implementation details: linked PRIVATE.
find_package(CGAL 5.5 REQUIRED)
add_library(sph_io STATIC case.cpp mesh_shape.cpp vtk_io.cpp run.cpp surface_io.cpp surface_run.cpp)
add_library(sph::io ALIAS sph_io)
target_link_libraries(sph_io PUBLIC sph::solver sph::surface PRIVATE CGAL::CGAL ${VTK_LIBRARIES} nlohmann_json::nlohmann_json sph_warnings)
vtk_module_autoinit(TARGETS sph_io MODULES ${VTK_LIBRARIES})
