# The Python module's tests (pytest), run by the interpreter the module is built for, with
# the built module and program. Without the module, or without pytest, each is registered
# as skipped (exit 77) with a message saying why.
set(reason "")
if(NOT GRAINFLOW_PYTHON_MODULE)
  set(reason "the grainflow Python module is not built (see the CMake messages)")
else()
  execute_process(COMMAND "${Python3_EXECUTABLE}" -c "import pytest"
                  RESULT_VARIABLE no_pytest OUTPUT_QUIET ERROR_QUIET)
  if(no_pytest)
    set(reason "pytest is missing for ${Python3_EXECUTABLE} (Debian: python3-pytest)")
  endif()
endif()
foreach(name correlate series read locking example)
  set(test python_${name}_test)
  if(reason)
    add_test(NAME ${test} COMMAND sh -c "echo 'skipped: ${reason}'; exit 77")
    set_tests_properties(${test} PROPERTIES SKIP_RETURN_CODE 77 LABELS integration)
    continue()
  endif()
  add_test(NAME ${test}
           COMMAND "${Python3_EXECUTABLE}" -m pytest -q -p no:cacheprovider -rs
                   "--basetemp=${CMAKE_CURRENT_BINARY_DIR}/${name}.tmp"
                   "${CMAKE_CURRENT_SOURCE_DIR}/test_${name}.py")
  set_tests_properties(${test} PROPERTIES
    LABELS integration TIMEOUT 300
    WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}"
    ENVIRONMENT "PYTHONPATH=${GRAINFLOW_PYTHON_MODULE_DIR};GRAINFLOW_BINARY=$<TARGET_FILE:grainflow>;GRAINFLOW_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
endforeach()
