# Catch2 2.x tests, one *_test.cpp per header, registered with CTest by label:
# unit (small parts), integration (pipelines through the program), regression.
# Each module's tests live in a subfolder that calls grainflow_add_test().
find_package(Catch2 2 REQUIRED)

# One compiled Catch2 main shared by every test executable (it is slow to compile).
add_library(grainflow_catch_main OBJECT catch_main.cpp)
target_link_libraries(grainflow_catch_main PUBLIC Catch2::Catch2)

# grainflow_add_test(NAME <name> SOURCES <files> LIBS <targets> LABELS <labels>
#                    [TIMEOUT <s>])
function(grainflow_add_test)
  cmake_parse_arguments(T "" "NAME;TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES} $<TARGET_OBJECTS:grainflow_catch_main>)
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} Catch2::Catch2 grainflow::warnings
                                          grainflow::options)
  target_compile_definitions(${T_NAME} PRIVATE
    GRAINFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    GRAINFLOW_BINARY="$<TARGET_FILE:grainflow>")
  add_test(NAME ${T_NAME} COMMAND ${T_NAME})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  set_tests_properties(${T_NAME} PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT}
                       WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
endfunction()

add_subdirectory(common)
add_subdirectory(dic)
add_subdirectory(sph)
add_subdirectory(compare)
add_subdirectory(tools)
add_subdirectory(fuzz)
add_subdirectory(python)
