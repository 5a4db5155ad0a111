#pragma once
// Shared by the fuzz targets: a scratch folder per process, writing the input to a file,
// and the rule for what counts as a finding.
//
// Each target is one LLVMFuzzerTestOneInput. Built with GRAINFLOW_FUZZ it links
// libFuzzer; built always, it links replay_main.cpp, which feeds every corpus file
// through the same function so that the ordinary test suite checks the corpus.
//
// An input may make the libraries throw the errors a user sees (ConfigError,
// InputError, OutputError): that is the intended answer to bad input. Anything else
// escapes the target and is reported: another exception type (std::terminate), a crash,
// a sanitizer report, a leak, or a broken invariant (check() aborts).

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "grainflow/common/error.h"

namespace grainflow::fuzz {

// A folder of this process's own, removed at exit (parallel fuzz jobs do not collide).
inline const std::filesystem::path& scratch_folder() {
  static const std::filesystem::path folder = [] {
    const auto path =
        std::filesystem::temp_directory_path() / ("grainflow-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(path);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(scratch_folder(), ec);
    });
    return path;
  }();
  return folder;
}

inline std::filesystem::path write_input(const std::string& name, const std::uint8_t* data,
                                         std::size_t size) {
  const auto path = scratch_folder() / name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

// Runs `body`; the errors the program reports to the user are expected, anything else
// propagates to the fuzzer.
template <class F>
void expect_user_errors(F&& body) {
  try {
    body();
  } catch (const ConfigError&) {
  } catch (const InputError&) {
  } catch (const OutputError&) {
  }
}

// An invariant of the code under test; a failure is a finding.
inline void check(bool condition, const char* what) {
  if (!condition) {
    std::fprintf(stderr, "grainflow fuzz: invariant broken: %s\n", what);
    std::abort();
  }
}

}  // namespace grainflow::fuzz
