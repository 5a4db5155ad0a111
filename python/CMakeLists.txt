# The `grainflow` Python module: a thin binding of the libraries (correlation of a pair and
# of a series, synthetic series, the result readers), built for the interpreter
# cmake/GrainflowPython.cmake found.
pybind11_add_module(grainflow_python MODULE NO_EXTRAS
  module.cpp
  arrays.cpp
  correlate_binding.cpp
  series_binding.cpp
  synth_binding.cpp
  read_binding.cpp
)
# `import grainflow` finds grainflow.cpython-*.so; the program's target already has the name.
set_target_properties(grainflow_python PROPERTIES
  OUTPUT_NAME grainflow
  LIBRARY_OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
target_link_libraries(grainflow_python PRIVATE
  grainflow::dic grainflow::compare grainflow::common grainflow::warnings grainflow::options)
target_compile_definitions(grainflow_python PRIVATE
  GRAINFLOW_MODULE_VERSION="${PROJECT_VERSION}")
set(GRAINFLOW_PYTHON_MODULE_DIR "${CMAKE_CURRENT_BINARY_DIR}" PARENT_SCOPE)
install(TARGETS grainflow_python LIBRARY DESTINATION "${GRAINFLOW_INSTALL_PYTHONDIR}")
