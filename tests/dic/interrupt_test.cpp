// Ctrl-C during `grainflow correlate`: the run stops after the current pair with exit
// code 130, a message that says how to continue, and a result file that opens, holds
// every finished pair and says it is not complete.

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <thread>

#include <opencv2/imgcodecs.hpp>

#include "grainflow/common/h5.h"
#include "grainflow/dic/synth.h"

extern char** environ;

namespace fs = std::filesystem;
using namespace grainflow;

TEST_CASE("SIGINT stops after the current pair and keeps the finished ones", "[cli][dic]") {
  const fs::path dir =
      fs::temp_directory_path() / ("grainflow_interrupt_test_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  dic::SpeckleParams speckle;
  speckle.width = speckle.height = 128;
  const dic::SpecklePattern pattern(speckle);
  dic::MotionParams motion;
  motion.ux = 0.2;
  dic::CameraParams camera;
  camera.width = camera.height = 128;
  constexpr int frames = 150;
  for (int n = 0; n < frames; ++n) {
    cv::imwrite((dir / ("f_" + std::to_string(n) + ".png")).string(),
                dic::render_frame(pattern, dic::Motion(motion), n % 2, camera));
  }
  const fs::path out = dir / "run.h5";
  const std::string images = (dir / "f_%d.png").string(), output = out.string();
  std::vector<std::string> args{GRAINFLOW_BINARY, "correlate", "-q",    "--images", images,
                                "--step",         "8",         "--csv", "-o",       output};
  std::vector<char*> argv;
  for (auto& a : args)
    argv.push_back(a.data());
  argv.push_back(nullptr);
  const fs::path log = dir / "run.log";
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, log.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, GRAINFLOW_BINARY, &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  REQUIRE(spawned == 0);

  // The first pair's CSV appears once that pair is written: interrupt then.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!fs::exists(dir / "run_pair_0000.csv") && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  REQUIRE(fs::exists(dir / "run_pair_0000.csv"));
  kill(pid, SIGINT);
  int status = 0;
  REQUIRE(waitpid(pid, &status, 0) == pid);
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 130);
  std::ifstream in(log);
  const std::string message((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  CHECK_THAT(message, Catch::Contains("interrupted after"));
  CHECK_THAT(message, Catch::Contains("rerun with --resume to continue"));

  h5::File file = h5::open_grainflow_file(out, "dic");
  CHECK(h5::read_integer_attribute(file.id(), "complete") == 0);
  const auto time = h5::read_dataset<double>(file.id(), "/stages/time");
  CHECK(time.size() >= 1);
  CHECK(time.size() < static_cast<std::size_t>(frames - 1));
  // Every stack holds the same finished pairs.
  CHECK(h5::dataset_dims(file.id(), "/fields/u")[0] == time.size());
  CHECK(h5::dataset_dims(file.id(), "/fields/status")[0] == time.size());
}
