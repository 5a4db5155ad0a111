# `cmake --install` into a fresh prefix inside the build tree, then the installed program,
# run from an empty folder outside the source tree: --version names the version, the build
# and the installed data folder; a bundled scenario named as in the README
# (data/scenarios/...) is found in the installed data and simulated for a millisecond.
# With -DPYTHON=<interpreter> (the Python module is built), the installed module in
# PREFIX/PYTHON_DIR is imported from there and reads that run.
# cmake -DBUILD_DIR=... -DPREFIX=... -DVERSION=... [-DPYTHON=... -DPYTHON_DIR=...]
#       -P install_test.cmake

file(REMOVE_RECURSE "${PREFIX}")
execute_process(COMMAND "${CMAKE_COMMAND}" --install "${BUILD_DIR}" --prefix "${PREFIX}"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed (${rc}):\n${out}")
endif()

set(program "${PREFIX}/bin/grainflow")
foreach(file "${program}" "${PREFIX}/share/grainflow/data/scenarios/column_collapse.toml"
        "${PREFIX}/share/doc/grainflow/README.md" "${PREFIX}/share/doc/grainflow/formats.md")
  if(NOT EXISTS "${file}")
    message(FATAL_ERROR "not installed: ${file}")
  endif()
endforeach()

set(work "${PREFIX}/work")
file(MAKE_DIRECTORY "${work}")

execute_process(COMMAND "${program}" --version WORKING_DIRECTORY "${work}"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message(STATUS "grainflow --version:\n${out}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "--version failed (${rc}): ${err}")
endif()
file(REAL_PATH "${PREFIX}/share/grainflow" data)
foreach(expected "grainflow ${VERSION}\n" "build: " "(${BUILD_TYPE})" "data: ${data}")
  string(FIND "${out}" "${expected}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "--version does not say '${expected}':\n${out}")
  endif()
endforeach()

execute_process(COMMAND "${program}" simulate --config data/scenarios/column_collapse.toml
                        --time.end 0.001 -o run.h5
                WORKING_DIRECTORY "${work}"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT EXISTS "${work}/run.h5")
  message(FATAL_ERROR "installed simulate failed (${rc}):\n${out}\n${err}")
endif()
string(FIND "${err}" "read from the installed ${data}/data/scenarios/column_collapse.toml" at)
if(at EQUAL -1)
  message(FATAL_ERROR "simulate did not say where it read the scenario from:\n${err}")
endif()
execute_process(COMMAND "${program}" info run.h5 WORKING_DIRECTORY "${work}"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "installed info of the run failed (${rc}):\n${out}\n${err}")
endif()

# A name found neither here nor in the installed data is still an error naming it.
execute_process(COMMAND "${program}" simulate --config data/scenarios/no_such.toml -o x.h5
                WORKING_DIRECTORY "${work}"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
string(FIND "${err}" "File does not exist: data/scenarios/no_such.toml" at)
if(NOT rc EQUAL 2 OR at EQUAL -1)
  message(FATAL_ERROR "a missing configuration gave ${rc}:\n${err}")
endif()

# The installed Python module, found through PYTHONPATH only (no source or build tree on it),
# reads the installed program's run.
if(PYTHON)
  set(module_dir "${PREFIX}/${PYTHON_DIR}")
  file(GLOB module "${module_dir}/grainflow*.so")
  if(NOT module)
    message(FATAL_ERROR "the Python module is not installed in ${module_dir}")
  endif()
  execute_process(COMMAND "${CMAKE_COMMAND}" -E env "PYTHONPATH=${module_dir}" "${PYTHON}" -c
                          "import grainflow; s = grainflow.read_simulation('run.h5'); print(grainflow.__file__, len(s['time']), len(s['snapshots'][0]['x']))"
                  WORKING_DIRECTORY "${work}"
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  message(STATUS "installed Python module: ${out}")
  string(FIND "${out}" "${module_dir}/grainflow" at)
  if(NOT rc EQUAL 0 OR at EQUAL -1)
    message(FATAL_ERROR "the installed Python module failed (${rc}):\n${out}\n${err}")
  endif()
endif()
