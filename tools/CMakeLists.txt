# The `grainflow` program: one thin main.cpp and one file per subcommand. The subcommands
# are a library of their own so that tests/fuzz can resolve configurations against the
# program's real schemas.
add_library(grainflow_commands STATIC
  alignment_keys.cpp
  cmd_compare.cpp
  cmd_correlate.cpp
  cmd_export.cpp
  cmd_info.cpp
  cmd_plot.cpp
  cmd_render.cpp
  cmd_simulate.cpp
  cmd_synth.cpp
  correlate_tracking.cpp
  installed_data.cpp
  run_files.cpp
  speckle_keys.cpp
)
add_library(grainflow::commands ALIAS grainflow_commands)
target_include_directories(grainflow_commands PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(grainflow_commands
  PUBLIC grainflow::common grainflow::dic grainflow::sph grainflow::compare CLI11::CLI11
         grainflow::options
  PRIVATE grainflow::warnings)

if(NLopt_FOUND)
  target_sources(grainflow_commands PRIVATE cmd_calibrate.cpp)
  target_compile_definitions(grainflow_commands PUBLIC GRAINFLOW_CALIBRATE=1)
endif()

add_executable(grainflow main.cpp)
target_link_libraries(grainflow PRIVATE
  grainflow::commands grainflow::warnings grainflow::options)
