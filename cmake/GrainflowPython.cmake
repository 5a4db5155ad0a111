# Finds what the Python module needs and sets GRAINFLOW_PYTHON_MODULE when it can be built.
# Debian's interpreter is the one whose dist-packages hold NumPy and where the module is
# installed, and a pyenv or virtual environment first on PATH would hide it, so
# /usr/bin/python3 is asked first (-DPython3_EXECUTABLE=... picks another).
set(GRAINFLOW_PYTHON_MODULE OFF)
if(NOT GRAINFLOW_PYTHON)
  message(STATUS "grainflow: Python module off (GRAINFLOW_PYTHON=OFF)")
  return()
endif()
if(GRAINFLOW_SANITIZE OR GRAINFLOW_FUZZ)
  # An instrumented extension needs the sanitizer runtime loaded before the interpreter.
  message(STATUS "grainflow: Python module skipped in a sanitizer or fuzzing build")
  return()
endif()
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module NumPy)
if(NOT Python3_FOUND OR NOT Python3_NumPy_FOUND OR NOT Python3_Development.Module_FOUND)
  message(STATUS "grainflow: Python module skipped: no Python 3 with its headers and NumPy "
                 "(Debian: python3-dev python3-numpy)")
  return()
endif()
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "grainflow: Python module skipped: pybind11 not found (Debian: pybind11-dev)")
  return()
endif()
set(GRAINFLOW_PYTHON_MODULE ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
# Where `cmake --install` puts the module under the prefix P: Debian's interpreter looks in
# P/lib/python3.X/dist-packages for P = /usr/local and /usr; another prefix goes on PYTHONPATH.
set(GRAINFLOW_INSTALL_PYTHONDIR
    "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages" CACHE STRING
    "Folder under the install prefix for the grainflow Python module")
message(STATUS "grainflow: Python module for ${Python3_EXECUTABLE} (${Python3_VERSION}, "
               "NumPy ${Python3_NumPy_VERSION}, pybind11 ${pybind11_VERSION})")
