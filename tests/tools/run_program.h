#pragma once
// Runs the `grainflow` program in a shell for integration tests and captures what it
// printed (stdout and stderr together) and its exit code.

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace grainflow::test {

struct ProgramResult {
  int exit_code = -1;
  std::string output;
};

// A fresh, empty folder "<name>_<pid>" under the temporary folder, made once per process:
// other build trees may run the same test at the same time.
inline std::filesystem::path process_scratch(const std::string& name) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / (name + "_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Runs `command` in a shell and captures what it printed to stdout (redirect stderr in the
// command to get both).
inline ProgramResult run_shell(const std::string& command) {
  ProgramResult result;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe)
    return result;
  std::array<char, 4096> buffer{};
  std::size_t n = 0;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
    result.output.append(buffer.data(), n);
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return result;
}

inline ProgramResult run_grainflow(const std::string& arguments) {
  return run_shell(std::string("'") + GRAINFLOW_BINARY + "' " + arguments + " 2>&1");
}

// The arguments single-quoted for the shell, each followed by a space.
inline std::string quoted_arguments(const std::vector<std::string>& args) {
  std::string line;
  for (const auto& a : args)
    line.append(1, '\'').append(a).append("' ");
  return line;
}

// The arguments of a small `simulate` run for the resume and lock tests: a 1600-particle
// column collapse (1067 steps to 50 ms, about a second on one core), a snapshot every 20
// steps, the time series every `series_every` steps.
inline std::vector<std::string> column_collapse_args(const std::filesystem::path& output,
                                                     const std::string& threads,
                                                     const std::string& end,
                                                     const std::string& series_every = "20") {
  const std::filesystem::path scenario =
      std::filesystem::path(GRAINFLOW_SOURCE_DIR) / "data" / "scenarios" / "column_collapse.toml";
  return {"simulate", "-q", "--config", scenario.string(), "--particles.spacing", "0.0025",
          "--column.width", "0.1", "--column.height", "0.1", "--time.end", end,
          "--output.snapshot_interval", "0", "--output.snapshot_every", "20",
          "--output.series_every", series_every, "--solver.threads", threads, "-o",
          output.string()};
}

// The whole text of a file the program wrote.
inline std::string file_text(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// How often `what` occurs in `text` (overlapping occurrences counted).
inline std::size_t occurrences(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1))
    ++n;
  return n;
}

}  // namespace grainflow::test
