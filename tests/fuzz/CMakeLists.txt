# libFuzzer targets (SPH_FUZZ=ON, clang; the fuzz preset). scripts/fuzz builds and runs them.
# Each links libFuzzer's main(); the libraries were compiled with -fsanitize=fuzzer-no-link.
function(sph_fuzz_target name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE sph::io sph_warnings)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

sph_fuzz_target(fuzz_case)
sph_fuzz_target(fuzz_particles)
sph_fuzz_target(fuzz_pvd)
