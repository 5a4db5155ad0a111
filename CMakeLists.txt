cmake_minimum_required(VERSION 3.22)
project(grainflow VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Digital speckle photography and SPH for granular flow")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GRAINFLOW_OPENMP "Parallelise facets and particles with OpenMP" ON)
option(GRAINFLOW_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(GRAINFLOW_BENCHMARKS "Build the benchmarks in bench/" ON)
option(GRAINFLOW_TESTS "Build the tests in tests/" ON)
option(GRAINFLOW_NATIVE "Optimise for the building machine (-march=native)" OFF)
option(GRAINFLOW_FUZZ
       "Instrument for libFuzzer (ASan + UBSan) and build the fuzz targets in tests/fuzz (clang)"
       OFF)
if(GRAINFLOW_FUZZ AND NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "GRAINFLOW_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()
if(GRAINFLOW_FUZZ AND GRAINFLOW_SANITIZE)
  message(FATAL_ERROR "GRAINFLOW_FUZZ already builds with ASan and UBSan; leave GRAINFLOW_SANITIZE off")
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GrainflowWarnings)
include(GrainflowDependencies)

configure_file(cmake/version.h.in
               "${CMAKE_CURRENT_BINARY_DIR}/generated/grainflow/common/version.h" @ONLY)

add_subdirectory(common)
add_subdirectory(dic)
add_subdirectory(sph)
add_subdirectory(compare)
add_subdirectory(tools)

if(GRAINFLOW_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GRAINFLOW_BENCHMARKS)
  add_subdirectory(bench)
endif()
