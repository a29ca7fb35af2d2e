# sph::io: case files (JSON) -> scenes, VTK XML particle files and .pvd collections, and the run
# loop that ties them to the solver. VTK is an implementation detail: linked PRIVATE.
add_library(sph_io STATIC case.cpp vtk_io.cpp run.cpp surface_io.cpp surface_run.cpp checkpoint.cpp)
add_library(sph::io ALIAS sph_io)
target_link_libraries(sph_io PUBLIC sph::solver sph::surface PRIVATE ${VTK_LIBRARIES} nlohmann_json::nlohmann_json sph_warnings)
vtk_module_autoinit(TARGETS sph_io MODULES ${VTK_LIBRARIES})
