#pragma once
// Runs the `grainflow` program in the background for tests that signal it mid-run
// (SIGKILL, SIGINT): start it with its output going to a log file, wait for a sign of
// progress on disk, signal it, collect its exit status.

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace grainflow::test {

// The program with `arguments`, stdout and stderr appended to `log`. Returns the pid
// (0 if it could not be started).
inline pid_t start_grainflow(const std::vector<std::string>& arguments,
                             const std::filesystem::path& log) {
  std::vector<std::string> args{GRAINFLOW_BINARY};
  args.insert(args.end(), arguments.begin(), arguments.end());
  std::vector<char*> argv;
  for (auto& a : args)
    argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(),
                                   O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  pid_t pid = 0;
  const int failed = posix_spawn(&pid, GRAINFLOW_BINARY, &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return failed ? 0 : pid;
}

struct ExitStatus {
  bool exited = false;  // ended by itself (exit code valid)
  int code = -1;
  int signal = 0;  // the signal that ended it, if not
};

inline ExitStatus wait_for_exit(pid_t pid) {
  int status = 0;
  ExitStatus out;
  if (waitpid(pid, &status, 0) != pid)
    return out;
  out.exited = WIFEXITED(status);
  out.code = out.exited ? WEXITSTATUS(status) : -1;
  out.signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
  return out;
}

// Polls `ready` every 2 ms until it holds or `timeout` passes; returns whether it held.
inline bool wait_until(const std::function<bool()>& ready, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!ready()) {
    if (std::chrono::steady_clock::now() > deadline)
      return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
}

inline std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// Complete lines in a text file (one being written counts up to its last newline).
inline std::size_t count_lines(const std::filesystem::path& path) {
  const std::string text = read_text(path);
  std::size_t n = 0;
  for (const char c : text)
    n += c == '\n';
  return n;
}

}  // namespace grainflow::test
