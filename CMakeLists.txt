cmake_minimum_required(VERSION 3.22)
# C is enabled because PCL's config pulls in VTK, which needs MPI found with C.
project(perch VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PERCH_WERROR "Treat warnings as errors (on in CI)" OFF)
option(PERCH_BUILD_TESTS "Build the test suite" ON)
option(PERCH_BUILD_BENCHMARKS "Build Google Benchmark programs" ON)
option(PERCH_BUILD_FUZZERS "Build the libFuzzer targets (clang only; see scripts/fuzz.sh)" OFF)

add_compile_options(-Wall -Wextra -Wpedantic -Wno-deprecated-copy)
if(PERCH_WERROR)
  add_compile_options(-Werror)
endif()

include(cmake/PerchDependencies.cmake)
include(cmake/PerchModule.cmake)

add_subdirectory(core)
add_subdirectory(factors)
add_subdirectory(backend)
add_subdirectory(mapping)
add_subdirectory(frontend)
add_subdirectory(landing)
add_subdirectory(sim)
add_subdirectory(tools)

if(PERCH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
