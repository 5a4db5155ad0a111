# Compiler flags shared by every grainflow target, as INTERFACE targets so that each
# target opts in with target_link_libraries and nothing leaks into third-party code.
add_library(grainflow_warnings INTERFACE)
add_library(grainflow::warnings ALIAS grainflow_warnings)
target_compile_options(grainflow_warnings INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                 -Wno-sign-conversion -Wnon-virtual-dtor>)

add_library(grainflow_options INTERFACE)
add_library(grainflow::options ALIAS grainflow_options)
if(GRAINFLOW_NATIVE)
  target_compile_options(grainflow_options INTERFACE -march=native)
endif()
if(GRAINFLOW_SANITIZE)
  target_compile_options(grainflow_options INTERFACE
    -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(grainflow_options INTERFACE -fsanitize=address,undefined)
endif()
if(GRAINFLOW_FUZZ)
  # Coverage instrumentation for libFuzzer in every grainflow target; only the fuzz
  # targets themselves link libFuzzer's main (-fsanitize=fuzzer, tests/fuzz).
  target_compile_options(grainflow_options INTERFACE
    -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
    -fno-sanitize-recover=undefined)
  target_link_options(grainflow_options INTERFACE -fsanitize=address,undefined)
endif()
