# `cpack` in the build tree, then the package as dpkg sees it: its control fields (the
# libraries it depends on, found by dpkg-shlibdeps), its files under /usr, and the program
# unpacked into a scratch folder run from there (--version, a bundled scenario found in
# the packaged data).
# cmake -DBUILD_DIR=... -DWORK=... -DVERSION=... -DCPACK=... -DDPKG_DEB=... [-DPYTHON_DIR=...]
#       -P package_test.cmake

file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
execute_process(COMMAND "${CPACK}" -G DEB -B "${WORK}/out" --config "${BUILD_DIR}/CPackConfig.cmake"
                WORKING_DIRECTORY "${BUILD_DIR}"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cpack failed (${rc}):\n${out}")
endif()
file(GLOB packages "${WORK}/out/grainflow_${VERSION}_*.deb")
list(LENGTH packages count)
if(NOT count EQUAL 1)
  message(FATAL_ERROR "expected one grainflow_${VERSION}_<arch>.deb in ${WORK}/out, found: ${packages}")
endif()
list(GET packages 0 deb)

execute_process(COMMAND "${DPKG_DEB}" --field "${deb}" Package Version Depends
                RESULT_VARIABLE rc OUTPUT_VARIABLE fields ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "dpkg-deb --field failed (${rc}): ${err}")
endif()
message(STATUS "control fields:\n${fields}")
foreach(expected "Package: grainflow" "Version: ${VERSION}" "libhdf5" "libfftw3" "libopencv")
  string(FIND "${fields}" "${expected}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "the package's control fields lack '${expected}':\n${fields}")
  endif()
endforeach()

execute_process(COMMAND "${DPKG_DEB}" --contents "${deb}"
                RESULT_VARIABLE rc OUTPUT_VARIABLE contents ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "dpkg-deb --contents failed (${rc}): ${err}")
endif()
set(expected_files ./usr/bin/grainflow ./usr/share/grainflow/data/scenarios/column_collapse.toml
    ./usr/share/doc/grainflow/README.md)
if(PYTHON_DIR)
  list(APPEND expected_files "./usr/${PYTHON_DIR}/grainflow")
  string(FIND "${fields}" "python3-numpy" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "the package holds the Python module but does not depend on NumPy:\n${fields}")
  endif()
endif()
foreach(file ${expected_files})
  string(FIND "${contents}" "${file}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "not in the package: ${file}\n${contents}")
  endif()
endforeach()

# Unpacked (not installed: the test must not touch the machine's /usr), the program finds
# its data beside itself, as it would in /usr.
set(root "${WORK}/root")
execute_process(COMMAND "${DPKG_DEB}" --extract "${deb}" "${root}" RESULT_VARIABLE rc
                ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "dpkg-deb --extract failed (${rc}): ${err}")
endif()
set(program "${root}/usr/bin/grainflow")
file(MAKE_DIRECTORY "${WORK}/run")
execute_process(COMMAND "${program}" --version WORKING_DIRECTORY "${WORK}/run"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
file(REAL_PATH "${root}/usr/share/grainflow" data)
string(FIND "${out}" "data: ${data}" at)
if(NOT rc EQUAL 0 OR at EQUAL -1)
  message(FATAL_ERROR "the packaged --version failed or names another data folder (${rc}):\n${out}${err}")
endif()
execute_process(COMMAND "${program}" simulate --config data/scenarios/column_collapse.toml
                        --time.end 0.001 -o run.h5
                WORKING_DIRECTORY "${WORK}/run"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT EXISTS "${WORK}/run/run.h5")
  message(FATAL_ERROR "the packaged simulate failed (${rc}):\n${out}\n${err}")
endif()
