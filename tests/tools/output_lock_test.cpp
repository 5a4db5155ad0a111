// Two runs into one output: while `simulate` or `correlate` writes a result, a second run
// with the same output (or another result but the same time series) is refused with exit
// code 4 ("in use by process N") before it has touched anything, and the first run's
// result ends complete and readable. The first run
// is held with SIGSTOP while the second one tries, so that the test does not depend on how
// fast either runs. A run killed with SIGKILL leaves its lock file unlocked: the next run
// (here `--resume`) goes on and removes it.

#include <signal.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <string>

#include "background_program.h"
#include "grainflow/common/h5.h"
#include "run_program.h"

namespace fs = std::filesystem;
using namespace grainflow;

namespace {

const fs::path& scratch() {
  static const fs::path dir = test::process_scratch("grainflow_output_lock_test");
  return dir;
}

// The resume tests' column collapse, to 80 ms (about 2 s on one core).
std::vector<std::string> simulate_args(const fs::path& output) {
  return test::column_collapse_args(output, "1", "0.08");
}

fs::path lock_file(const fs::path& output) {
  std::string name = ".";  // appended: `"." + name` trips GCC 12's -Wrestrict
  name += output.filename().string();
  name += ".lock";
  return output.parent_path() / name;
}

std::int64_t complete_flag(const fs::path& file) {
  h5::File f(file, h5::File::Mode::read);
  return h5::read_integer_attribute(f.id(), "complete");
}

std::size_t stack_length(const fs::path& file, const std::string& stack) {
  h5::File f(file, h5::File::Mode::read);
  return h5::dataset_dims(f.id(), stack)[0];
}

// Starts `args`, waits until its output holds `stack` entries, stops it with SIGSTOP and
// returns its pid.
pid_t start_and_hold(const std::vector<std::string>& args, const fs::path& output,
                     const fs::path& csv, const fs::path& log) {
  const pid_t pid = test::start_grainflow(args, log);
  REQUIRE(pid > 0);
  const bool running =
      test::wait_until([&] { return fs::exists(lock_file(output)) && test::count_lines(csv) >= 3; },
                       std::chrono::seconds(60));
  INFO(test::read_text(log));
  REQUIRE(running);
  REQUIRE(kill(pid, SIGSTOP) == 0);
  return pid;
}

}  // namespace

TEST_CASE("a second simulate into the same output is refused and the first run's result kept",
          "[output_lock]") {
  const fs::path out = scratch() / "sim" / "run.h5";
  const fs::path csv = scratch() / "sim" / "run.csv";
  const pid_t first = start_and_hold(simulate_args(out), out, csv, scratch() / "sim.log");

  const auto second = test::run_grainflow(test::quoted_arguments(simulate_args(out)));
  INFO(second.output);
  CHECK(second.exit_code == 4);
  const std::string refusal = out.string() + "': in use by process " + std::to_string(first);
  CHECK_THAT(second.output, Catch::Contains(refusal));
  // The same with --resume: a resume must not cut back a file that is being written.
  auto resume = simulate_args(out);
  resume.push_back("--resume");
  const auto third = test::run_grainflow(test::quoted_arguments(resume));
  INFO(third.output);
  CHECK(third.exit_code == 4);

  REQUIRE(kill(first, SIGCONT) == 0);
  const auto status = test::wait_for_exit(first);
  INFO(test::read_text(scratch() / "sim.log"));
  CHECK(status.exited);
  CHECK(status.code == 0);
  CHECK(complete_flag(out) == 1);
  CHECK(stack_length(out, "/snapshots/time") > 50);
  CHECK_FALSE(fs::exists(lock_file(out)));
}

TEST_CASE("a run into another result but the same time series is refused too", "[output_lock]") {
  const fs::path out = scratch() / "series" / "a.h5";
  const fs::path csv = scratch() / "series" / "shared.csv";
  auto first_args = simulate_args(out);
  first_args.insert(first_args.end(), {"--output.series", csv.string()});
  const pid_t first = start_and_hold(first_args, out, csv, scratch() / "series.log");

  const fs::path other = scratch() / "series" / "b.h5";
  auto second_args = simulate_args(other);
  second_args.insert(second_args.end(), {"--output.series", csv.string()});
  const auto second = test::run_grainflow(test::quoted_arguments(second_args));
  INFO(second.output);
  CHECK(second.exit_code == 4);
  CHECK_THAT(second.output,
             Catch::Contains(csv.string() + "': in use by process " + std::to_string(first)));
  CHECK_FALSE(fs::exists(other));  // refused before it wrote anything
  CHECK_FALSE(fs::exists(lock_file(other)));

  REQUIRE(kill(first, SIGCONT) == 0);
  const auto status = test::wait_for_exit(first);
  CHECK(status.code == 0);
  CHECK(complete_flag(out) == 1);
  CHECK(test::count_lines(csv) > 3);
  CHECK_FALSE(fs::exists(lock_file(csv)));
  CHECK_FALSE(fs::exists(lock_file(out)));
}

TEST_CASE("a second correlate into the same output is refused and the first run's result kept",
          "[output_lock]") {
  const fs::path dir = scratch() / "dic";
  fs::create_directories(dir);
  const auto synth = test::run_grainflow(
      "synth -q --image.width 128 --image.height 128 -n 40 --motion translation --ux 0.4 -o '" +
      (dir / "f_%03d.png").string() + "' --truth '" + (dir / "truth.h5").string() + "'");
  INFO(synth.output);
  REQUIRE(synth.exit_code == 0);
  const fs::path out = dir / "run.h5";
  const std::vector<std::string> args{"correlate", "-q",
                                      "--images",  (dir / "f_%03d.png").string(),
                                      "--facet",   "16",
                                      "--step",    "4",
                                      "--csv",     "--run.threads",
                                      "1",         "-o",
                                      out.string()};
  // Pair CSV files appear one per pair: the third one means the run is well under way.
  const pid_t first = start_and_hold(args, out, dir / "run_pair_0002.csv", scratch() / "dic.log");

  const auto second = test::run_grainflow(test::quoted_arguments(args));
  INFO(second.output);
  CHECK(second.exit_code == 4);
  CHECK_THAT(second.output, Catch::Contains("in use by process " + std::to_string(first)));

  REQUIRE(kill(first, SIGCONT) == 0);
  const auto status = test::wait_for_exit(first);
  INFO(test::read_text(scratch() / "dic.log"));
  CHECK(status.code == 0);
  CHECK(complete_flag(out) == 1);
  CHECK(stack_length(out, "/stages/time") == 39);
  CHECK_FALSE(fs::exists(lock_file(out)));
}

TEST_CASE("the lock file of a killed run stops nobody", "[output_lock]") {
  const fs::path out = scratch() / "killed" / "run.h5";
  const fs::path csv = scratch() / "killed" / "run.csv";
  const pid_t first = start_and_hold(simulate_args(out), out, csv, scratch() / "killed.log");
  REQUIRE(kill(first, SIGKILL) == 0);
  test::wait_for_exit(first);
  CHECK(fs::exists(lock_file(out)));

  auto resume = simulate_args(out);
  resume.push_back("--resume");
  const auto r = test::run_grainflow(test::quoted_arguments(resume));
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK(complete_flag(out) == 1);
  CHECK_FALSE(fs::exists(lock_file(out)));
}
