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
option(GRAINFLOW_PYTHON
       "Build the grainflow Python module in python/ (needs pybind11 and NumPy; off where they are missing)"
       ON)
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

# `grainflow --version` names the build: the checkout's git describe when CMake ran, and
# the build type. The installed program finds its data relative to its own folder.
include(GNUInstallDirs)
set(GRAINFLOW_GIT_DESCRIBE "unknown (not built from a git checkout)")
find_package(Git QUIET)
if(GIT_FOUND)
  execute_process(COMMAND "${GIT_EXECUTABLE}" describe --always --dirty --tags
                  WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}"
                  OUTPUT_VARIABLE describe OUTPUT_STRIP_TRAILING_WHITESPACE
                  RESULT_VARIABLE describe_result ERROR_QUIET)
  if(describe_result EQUAL 0 AND describe)
    set(GRAINFLOW_GIT_DESCRIBE "${describe}")
  endif()
endif()
if(CMAKE_CONFIGURATION_TYPES)
  set(GRAINFLOW_BUILD_TYPE "multi-config")
else()
  set(GRAINFLOW_BUILD_TYPE "${CMAKE_BUILD_TYPE}")
endif()
set(GRAINFLOW_INSTALL_DATADIR "${CMAKE_INSTALL_DATADIR}/grainflow")
if(IS_ABSOLUTE "${CMAKE_INSTALL_BINDIR}" OR IS_ABSOLUTE "${GRAINFLOW_INSTALL_DATADIR}")
  set(GRAINFLOW_DATA_FROM_BIN "${CMAKE_INSTALL_FULL_DATADIR}/grainflow")
else()
  file(RELATIVE_PATH GRAINFLOW_DATA_FROM_BIN "/prefix/${CMAKE_INSTALL_BINDIR}"
       "/prefix/${GRAINFLOW_INSTALL_DATADIR}")
endif()
configure_file(cmake/build_info.h.in
               "${CMAKE_CURRENT_BINARY_DIR}/generated/grainflow/build_info.h" @ONLY)

# The Python module links the libraries into a shared object, so they are built as
# position-independent code when it is built (cmake/GrainflowPython.cmake).
include(GrainflowPython)

add_subdirectory(common)
add_subdirectory(dic)
add_subdirectory(sph)
add_subdirectory(compare)
add_subdirectory(tools)
if(GRAINFLOW_PYTHON_MODULE)
  add_subdirectory(python)
endif()

# cmake --install build --prefix P: the program in P/bin, the scenarios and demo
# configurations in P/share/grainflow/data, the documentation in P/share/doc/grainflow.
install(TARGETS grainflow RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")
install(DIRECTORY data DESTINATION "${GRAINFLOW_INSTALL_DATADIR}")
install(FILES README.md DESTINATION "${CMAKE_INSTALL_DOCDIR}")
install(DIRECTORY docs/ DESTINATION "${CMAKE_INSTALL_DOCDIR}")

# A Debian package of what `cmake --install` puts in place, under /usr, its dependencies
# found by dpkg-shlibdeps: `cd build && cpack` writes grainflow_<version>_<arch>.deb.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME grainflow)
set(CPACK_PACKAGE_CONTACT "grainflow developers")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "granular flow: digital image correlation, SPH simulation and their comparison")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
if(GRAINFLOW_PYTHON_MODULE)
  # The module is built for this interpreter's version and imports NumPy; dpkg-shlibdeps
  # adds the libraries.
  set(CPACK_DEBIAN_PACKAGE_DEPENDS
      "python3 (>= ${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}), python3 (<< ${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}.99), python3-numpy")
endif()
include(CPack)

if(GRAINFLOW_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GRAINFLOW_BENCHMARKS)
  add_subdirectory(bench)
endif()
