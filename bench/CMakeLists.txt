# Benchmarks: built with the project, never run as tests. See each file's header for the command.
add_executable(sph_solver_bench solver_bench.cpp)
target_link_libraries(sph_solver_bench PRIVATE sph::io benchmark::benchmark sph_warnings)
target_compile_definitions(sph_solver_bench PRIVATE SPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Surface one ~1M-particle frame: time per stage, against ParaView's route (vtkSPHInterpolator +
# vtkFlyingEdges3D) on the same grid. See the file's header for the command.
find_package(VTK 9.1 REQUIRED COMPONENTS FiltersPoints FiltersCore CommonDataModel
             CommonExecutionModel CommonCore)
add_executable(sph_surface_bench surface_bench.cpp)
target_link_libraries(sph_surface_bench PRIVATE sph::surface VTK::FiltersPoints VTK::FiltersCore
  VTK::CommonDataModel VTK::CommonExecutionModel VTK::CommonCore sph_warnings)
vtk_module_autoinit(TARGETS sph_surface_bench MODULES VTK::FiltersPoints VTK::FiltersCore)

# The surface module's splatting and marching cubes as Google Benchmarks (the same frame).
add_executable(sph_surface_phases_bench surface_phases_bench.cpp)
target_link_libraries(sph_surface_phases_bench PRIVATE sph::surface benchmark::benchmark
  sph_warnings)
