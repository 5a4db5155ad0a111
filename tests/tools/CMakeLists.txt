grainflow_add_test(NAME cli_test SOURCES cli_test.cpp LIBS grainflow::common LABELS integration)
add_dependencies(cli_test grainflow)
grainflow_add_test(NAME pipeline_test SOURCES pipeline_test.cpp LIBS grainflow::common
                   LABELS integration TIMEOUT 600)
add_dependencies(pipeline_test grainflow)
grainflow_add_test(NAME bad_input_test SOURCES bad_input_test.cpp LIBS grainflow::dic
                   LABELS integration TIMEOUT 120)
add_dependencies(bad_input_test grainflow)
# Killing, interrupting and resuming runs, and repeating them bit for bit: one thread per
# run (two where the determinism test compares thread counts).
foreach(name correlate_resume_test simulate_resume_test determinism_test output_lock_test)
  grainflow_add_test(NAME ${name} SOURCES ${name}.cpp LIBS grainflow::dic LABELS integration
                     TIMEOUT 120)
  add_dependencies(${name} grainflow)
endforeach()
