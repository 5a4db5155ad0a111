grainflow_add_test(NAME synth_test SOURCES synth_test.cpp LIBS grainflow::dic grainflow::fftw
                   LABELS unit)
grainflow_add_test(NAME dic_subpixel_test SOURCES subpixel_test.cpp LIBS grainflow::dic
                   LABELS unit TIMEOUT 60)
grainflow_add_test(NAME dic_bspline_test SOURCES bspline_test.cpp LIBS grainflow::dic
                   LABELS unit TIMEOUT 60)
grainflow_add_test(NAME dic_validation_test SOURCES validation_test.cpp LIBS grainflow::dic
                   LABELS unit TIMEOUT 60)
grainflow_add_test(NAME dic_accuracy_test SOURCES accuracy_test.cpp LIBS grainflow::dic
                   LABELS integration TIMEOUT 240)
grainflow_add_test(NAME dic_correlate_cli_test SOURCES correlate_cli_test.cpp LIBS grainflow::dic
                   LABELS integration TIMEOUT 120)
add_dependencies(dic_correlate_cli_test grainflow)
grainflow_add_test(NAME dic_plot_test SOURCES plot_test.cpp LIBS grainflow::dic LABELS unit
                   TIMEOUT 60)
grainflow_add_test(NAME dic_file_series_test SOURCES file_series_test.cpp LIBS grainflow::dic
                   LABELS unit TIMEOUT 60)
grainflow_add_test(NAME dic_image_series_test SOURCES image_series_test.cpp LIBS grainflow::dic
                   LABELS unit TIMEOUT 60)
grainflow_add_test(NAME dic_camera_series_test SOURCES camera_series_test.cpp LIBS grainflow::dic
                   LABELS unit TIMEOUT 60)
grainflow_add_test(NAME dic_facet_grid_test SOURCES facet_grid_test.cpp LIBS grainflow::dic
                   LABELS unit TIMEOUT 60)
grainflow_add_test(NAME dic_fft_correlator_test SOURCES fft_correlator_test.cpp
                   LIBS grainflow::dic grainflow::openmp LABELS unit TIMEOUT 60)
grainflow_add_test(NAME dic_icgn_test SOURCES icgn_test.cpp LIBS grainflow::dic LABELS unit
                   TIMEOUT 60)
grainflow_add_test(NAME dic_eulerian_test SOURCES eulerian_test.cpp LIBS grainflow::dic
                   LABELS unit TIMEOUT 60)
grainflow_add_test(NAME dic_plot_program_test SOURCES plot_program_test.cpp LIBS grainflow::dic
                   LABELS integration TIMEOUT 120)
add_dependencies(dic_plot_program_test grainflow)
grainflow_add_test(NAME dic_challenge_test SOURCES dic_challenge_test.cpp LIBS grainflow::dic
                   LABELS regression TIMEOUT 60)
grainflow_add_test(NAME dic_interrupt_test SOURCES interrupt_test.cpp LIBS grainflow::dic
                   LABELS integration TIMEOUT 120)
add_dependencies(dic_interrupt_test grainflow)
grainflow_add_test(NAME dic_lagrangian_test SOURCES lagrangian_test.cpp LIBS grainflow::dic
                   LABELS integration TIMEOUT 600)
grainflow_add_test(NAME dic_uncertainty_test SOURCES uncertainty_test.cpp LIBS grainflow::dic
                   LABELS integration TIMEOUT 120)
