# Fuzz targets (docs/reliability.md, scripts/fuzz.sh). Each fuzz_<name>.cpp defines one
# LLVMFuzzerTestOneInput. It is always built into a replay test that feeds every file of
# corpus/<name>/ through it (seeds and the regressions of fixed crashes), so the ordinary
# suite checks the corpus with any compiler; with GRAINFLOW_FUZZ (clang) it is also
# linked with libFuzzer as fuzz_<name>.
set(GRAINFLOW_FUZZ_TARGETS config image h5 external)
set(fuzz_libs_config grainflow::commands)
set(fuzz_libs_image grainflow::dic)
set(fuzz_libs_h5 grainflow::commands grainflow::compare grainflow::sph grainflow::dic)
set(fuzz_libs_external grainflow::compare)

foreach(name IN LISTS GRAINFLOW_FUZZ_TARGETS)
  add_executable(replay_fuzz_${name} fuzz_${name}.cpp replay_main.cpp)
  target_link_libraries(replay_fuzz_${name} PRIVATE ${fuzz_libs_${name}} grainflow::warnings
                                                    grainflow::options)
  add_test(NAME replay_fuzz_${name}
           COMMAND replay_fuzz_${name} "${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}")
  set_tests_properties(replay_fuzz_${name} PROPERTIES LABELS "unit;regression" TIMEOUT 120)

  if(GRAINFLOW_FUZZ)
    add_executable(fuzz_${name} fuzz_${name}.cpp)
    target_link_libraries(fuzz_${name} PRIVATE ${fuzz_libs_${name}} grainflow::warnings
                                               grainflow::options)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()
