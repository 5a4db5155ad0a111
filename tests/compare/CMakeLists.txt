grainflow_add_test(NAME alignment_test SOURCES alignment_test.cpp LIBS grainflow::compare LABELS unit)
grainflow_add_test(NAME resample_test SOURCES resample_test.cpp LIBS grainflow::compare LABELS unit)
grainflow_add_test(NAME metrics_test SOURCES metrics_test.cpp LIBS grainflow::compare LABELS unit)
grainflow_add_test(NAME render_test SOURCES render_test.cpp LIBS grainflow::compare LABELS unit)
grainflow_add_test(NAME closed_loop_test SOURCES closed_loop_test.cpp LIBS grainflow::compare LABELS integration)
grainflow_add_test(NAME simulation_file_test SOURCES simulation_file_test.cpp LIBS grainflow::compare LABELS integration)
grainflow_add_test(NAME external_data_test SOURCES external_data_test.cpp LIBS grainflow::compare ZLIB::ZLIB LABELS integration)
if(TARGET PkgConfig::MATIO)
  target_compile_definitions(external_data_test PRIVATE GRAINFLOW_HAVE_MATIO)
endif()
grainflow_add_test(NAME snapshot_plot_test SOURCES snapshot_plot_test.cpp LIBS grainflow::compare
                   LABELS integration TIMEOUT 120)
add_dependencies(snapshot_plot_test grainflow)
grainflow_add_test(NAME series_plot_test SOURCES series_plot_test.cpp LIBS grainflow::compare
                   LABELS integration TIMEOUT 60)
add_dependencies(series_plot_test grainflow)
grainflow_add_test(NAME measurement_test SOURCES measurement_test.cpp LIBS grainflow::compare
                   LABELS integration TIMEOUT 120)
add_dependencies(measurement_test grainflow)
