cmake_minimum_required(VERSION 3.25)
project(sph VERSION 0.1.0 LANGUAGES CXX)

# Every dependency comes from Debian's packages through find_package; nothing is downloaded.
option(SPH_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SPH_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(SPH_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SPH_FUZZ "Build the libFuzzer targets in tests/fuzz (needs clang; implies the sanitizers)" OFF)
set(SPH_ARCH "x86-64-v3" CACHE STRING "-march for the solver's hot loops (x86-64-v3: AVX2 and FMA)")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE TRUE)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(VTK 9.1 REQUIRED COMPONENTS CommonCore CommonDataModel IOXML IOCore)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)

add_library(sph_warnings INTERFACE)
target_compile_options(sph_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                       -Wno-sign-conversion
                       $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)  # GCC 12 false positives in <string>
# Undefined behaviour stops the program (no recovery), so a sanitizer report fails the test.
if(SPH_SANITIZE OR SPH_FUZZ)
  target_compile_options(sph_warnings INTERFACE -fsanitize=address,undefined
                         -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_link_options(sph_warnings INTERFACE -fsanitize=address,undefined -fno-sanitize-recover=all)
endif()
if(SPH_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SPH_FUZZ needs clang (libFuzzer): use the fuzz preset")
  endif()
  # Every library gets libFuzzer's coverage counters; only the targets link its main().
  target_compile_options(sph_warnings INTERFACE -fsanitize=fuzzer-no-link)
endif()

add_subdirectory(solver)
if(EXISTS ${PROJECT_SOURCE_DIR}/surface/CMakeLists.txt)
  add_subdirectory(surface)
endif()
add_subdirectory(io)
add_subdirectory(app)

if(SPH_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(SPH_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(SPH_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
