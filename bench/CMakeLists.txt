# Benchmarks: built with the project, never run as tests. See each file's header for the command.
add_executable(sph_solver_bench solver_bench.cpp)
target_link_libraries(sph_solver_bench PRIVATE sph::io benchmark::benchmark sph_warnings)
target_compile_definitions(sph_solver_bench PRIVATE SPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
