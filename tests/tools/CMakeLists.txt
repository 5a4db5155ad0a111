grainflow_add_test(NAME cli_test SOURCES cli_test.cpp LIBS grainflow::common LABELS integration)
add_dependencies(cli_test grainflow)
grainflow_add_test(NAME pipeline_test SOURCES pipeline_test.cpp LIBS grainflow::compare
                   LABELS integration TIMEOUT 600)
add_dependencies(pipeline_test grainflow)
grainflow_add_test(NAME bad_input_test SOURCES bad_input_test.cpp LIBS grainflow::dic
                   LABELS integration TIMEOUT 300)
add_dependencies(bad_input_test grainflow)
if(TARGET PkgConfig::MATIO)
  target_compile_definitions(bad_input_test PRIVATE GRAINFLOW_HAVE_MATIO)
endif()
# Killing, interrupting and resuming runs, and repeating them bit for bit: one thread per
# run (two where the determinism test compares thread counts).
foreach(name correlate_resume_test simulate_resume_test determinism_test output_lock_test)
  grainflow_add_test(NAME ${name} SOURCES ${name}.cpp LIBS grainflow::dic LABELS integration
                     TIMEOUT 300)
  add_dependencies(${name} grainflow)
endforeach()

# Every kind of .xmf opened with ParaView's (or VTK's) XDMF readers. Debian's python3-paraview
# lives beside the system Python, which a virtual environment or pyenv on PATH hides, so the
# system interpreter is asked first. Skipped (exit 77) when no reader is installed.
find_program(GRAINFLOW_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT GRAINFLOW_SYSTEM_PYTHON)
  find_program(GRAINFLOW_SYSTEM_PYTHON NAMES python3)
endif()
if(GRAINFLOW_SYSTEM_PYTHON)
  add_test(NAME xdmf_readers_test
           COMMAND ${GRAINFLOW_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/xdmf_readers_test.py
                   $<TARGET_FILE:grainflow> ${CMAKE_CURRENT_BINARY_DIR}/xdmf_readers_test.d)
  set_tests_properties(xdmf_readers_test PROPERTIES SKIP_RETURN_CODE 77 LABELS integration
                                                    TIMEOUT 300)
endif()
# Runs without a frame rate or a scale: the warning, the units attributes, compare's refusal.
grainflow_add_test(NAME correlate_units_test SOURCES correlate_units_test.cpp
                   LIBS grainflow::common LABELS integration TIMEOUT 300)
add_dependencies(correlate_units_test grainflow)
# The installed program, away from the source and build trees.
add_test(NAME install_test
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
                 -DPREFIX=${CMAKE_CURRENT_BINARY_DIR}/install_test_prefix
                 -DVERSION=${PROJECT_VERSION} -DBUILD_TYPE=${GRAINFLOW_BUILD_TYPE}
                 "-DPYTHON=$<$<BOOL:${GRAINFLOW_PYTHON_MODULE}>:${Python3_EXECUTABLE}>"
                 "-DPYTHON_DIR=${GRAINFLOW_INSTALL_PYTHONDIR}"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/install_test.cmake)
set_tests_properties(install_test PROPERTIES LABELS integration TIMEOUT 300)
# The Debian package (cpack), unpacked away from the trees: its files, its dependencies
# and the packaged program run from there. Needs dpkg-deb and dpkg-shlibdeps (dpkg-dev).
find_program(GRAINFLOW_DPKG_DEB dpkg-deb)
find_program(GRAINFLOW_DPKG_SHLIBDEPS dpkg-shlibdeps)
if(GRAINFLOW_DPKG_DEB AND GRAINFLOW_DPKG_SHLIBDEPS)
  add_test(NAME package_test
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
                   -DWORK=${CMAKE_CURRENT_BINARY_DIR}/package_test.d
                   -DVERSION=${PROJECT_VERSION} -DCPACK=${CMAKE_CPACK_COMMAND}
                   -DDPKG_DEB=${GRAINFLOW_DPKG_DEB}
                   "-DPYTHON_DIR=$<$<BOOL:${GRAINFLOW_PYTHON_MODULE}>:${GRAINFLOW_INSTALL_PYTHONDIR}>"
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/package_test.cmake)
  set_tests_properties(package_test PROPERTIES LABELS integration TIMEOUT 300)
else()
  message(STATUS "dpkg-deb or dpkg-shlibdeps not found: package_test is not registered")
endif()
# Other tools' data through the program: the README's route for external files.
grainflow_add_test(NAME external_compare_test SOURCES external_compare_test.cpp
                   LIBS grainflow::common LABELS integration TIMEOUT 300)
add_dependencies(external_compare_test grainflow)
# A 3-D run simulated, restarted and compared on a plane section through the program.
grainflow_add_test(NAME simulate_3d_test SOURCES simulate_3d_test.cpp
                   LIBS grainflow::common LABELS integration TIMEOUT 300)
add_dependencies(simulate_3d_test grainflow)
set_tests_properties(simulate_3d_test PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=1")
# VTK's own XML writers, every mode, against grainflow's reader of other solvers' snapshots.
# Skipped (exit 77) without VTK's Python modules.
if(GRAINFLOW_SYSTEM_PYTHON)
  add_test(NAME vtk_writers_test
           COMMAND ${GRAINFLOW_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/vtk_writers_test.py
                   $<TARGET_FILE:grainflow> ${CMAKE_CURRENT_BINARY_DIR}/vtk_writers_test.d)
  set_tests_properties(vtk_writers_test PROPERTIES SKIP_RETURN_CODE 77 LABELS integration
                                                   TIMEOUT 300)
endif()
# `grainflow export` in every format, read back by compare's readers of other tools' files
# and by HDF5 (the .mat file).
grainflow_add_test(NAME export_test SOURCES export_test.cpp LIBS grainflow::compare
                   LABELS integration TIMEOUT 300)
add_dependencies(export_test grainflow)
# The .mat file as matio (a MAT-file library of its own, Debian's matio-tools) reads it.
find_program(GRAINFLOW_MATDUMP matdump)
if(GRAINFLOW_MATDUMP)
  target_compile_definitions(export_test PRIVATE GRAINFLOW_MATDUMP="${GRAINFLOW_MATDUMP}")
  add_test(NAME export_matio_test COMMAND export_test "[matio]")
  set_tests_properties(export_matio_test PROPERTIES LABELS integration TIMEOUT 300
                       WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
else()
  target_compile_definitions(export_test PRIVATE GRAINFLOW_MATDUMP="")
  message(STATUS "matdump (matio-tools) not found: export_matio_test is not registered")
endif()
# The VTK export opened with ParaView's PVD reader, value for value against the CSV export.
# Skipped (exit 77) without ParaView's Python modules.
if(GRAINFLOW_SYSTEM_PYTHON)
  add_test(NAME export_readers_test
           COMMAND ${GRAINFLOW_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/export_readers_test.py
                   $<TARGET_FILE:grainflow> ${CMAKE_CURRENT_BINARY_DIR}/export_readers_test.d)
  set_tests_properties(export_readers_test PROPERTIES SKIP_RETURN_CODE 77 LABELS integration
                                                      TIMEOUT 300)
endif()
# Vector figures read back: an SPH snapshot (one disc per particle), a line plot (curves,
# no picture), a DIC stage (arrows as paths) and compare's maps as SVG and PDF (nine
# pictures, six colour bars). Skipped (exit 77) where grainflow was built without cairo,
# after checking plot's and compare's refusals.
if(GRAINFLOW_SYSTEM_PYTHON)
  add_test(NAME svg_figure_test
           COMMAND ${GRAINFLOW_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/svg_figure_test.py
                   $<TARGET_FILE:grainflow> ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/svg_figure_test.d)
  set_tests_properties(svg_figure_test PROPERTIES SKIP_RETURN_CODE 77 LABELS integration
                                                  TIMEOUT 120)
endif()
# The twin experiment of `grainflow calibrate` (built where NLopt is found): parameters
# recovered from a simulated, rendered and correlated run; resume bit for bit.
if(NLopt_FOUND)
  grainflow_add_test(NAME calibrate_test SOURCES calibrate_test.cpp LIBS grainflow::common
                     LABELS integration TIMEOUT 600)
  add_dependencies(calibrate_test grainflow)
  set_tests_properties(calibrate_test PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=1")
else()
  message(STATUS "NLopt not found: calibrate_test is not registered")
endif()
if(NLopt_FOUND)
  target_compile_definitions(bad_input_test PRIVATE GRAINFLOW_CALIBRATE=1)
endif()
