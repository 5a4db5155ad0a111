// `grainflow simulate --resume`: a run killed with SIGKILL leaves a file that opens and
// holds every finished snapshot; resumed, the snapshots, the time series and the XDMF
// sidecar end bit for bit equal to an uninterrupted run's; so does a 3-D run in air,
// whose gas phase is held between its solves (the snapshots' gas_state). Ctrl-C stops after the
// current step with exit code 130, the state saved and the hint to resume; the resumed
// run again equals the uninterrupted one (the snapshot written on SIGINT is off the
// schedule and is dropped). A file of another run is refused naming the key.

#include <catch2/catch.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "background_program.h"
#include "grainflow/common/h5.h"
#include "h5_compare.h"
#include "run_program.h"

namespace fs = std::filesystem;
using namespace grainflow;
using test::run_grainflow;

namespace {

const fs::path& scratch() {
  static const fs::path dir = grainflow::test::process_scratch("grainflow_simulate_resume_test");
  return dir;
}

std::vector<std::string> simulate_args(const fs::path& output, const std::string& threads = "1",
                                       const std::string& end = "0.05") {
  return grainflow::test::column_collapse_args(output, threads, end);
}

const fs::path& full_run() {
  static const fs::path out = [] {
    const fs::path o = scratch() / "full" / "run.h5";
    const auto r = run_grainflow(grainflow::test::quoted_arguments(simulate_args(o)));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    return o;
  }();
  return out;
}

std::string snapshot_group(std::size_t k) {
  char name[48];
  std::snprintf(name, sizeof name, "/snapshots/%06zu/", k);
  return name;
}

std::size_t snapshots_in(const fs::path& file) {
  h5::File f(file, h5::File::Mode::read);
  return h5::dataset_dims(f.id(), "/snapshots/time")[0];
}

// Starts the run, waits until its time series has `rows` rows and the sidecar names the
// snapshot written after the last of them (the sidecar is rewritten once a snapshot is
// flushed), then sends `signal`: the signal lands while the run computes the next 20
// steps. A SIGKILL inside the flush itself, a fraction of a millisecond per snapshot, can
// still leave a file that does not open (docs/formats.md); polling on the row alone, this
// test landed there about once in 30 runs.
test::ExitStatus signal_mid_run(const fs::path& output, int signal, std::size_t rows,
                                const std::vector<std::string>& args) {
  fs::create_directories(output.parent_path());
  const fs::path csv = fs::path(output).replace_extension(".csv");
  const fs::path xmf = fs::path(output).replace_extension(".xmf");
  const pid_t pid = test::start_grainflow(args, fs::path(output).replace_extension(".log"));
  REQUIRE(pid > 0);
  const std::string last = snapshot_group(rows - 1);
  const bool started = test::wait_until(
      [&] {
        return fs::exists(csv) && test::count_lines(csv) >= rows + 1 && fs::exists(xmf) &&
               test::read_text(xmf).find(last) != std::string::npos;
      },
      std::chrono::seconds(60));
  kill(pid, signal);
  const test::ExitStatus status = test::wait_for_exit(pid);
  REQUIRE(started);
  return status;
}

test::ExitStatus signal_mid_run(const fs::path& output, int signal, std::size_t rows) {
  return signal_mid_run(output, signal, rows, simulate_args(output));
}

// The 3-D die filling as bundled, in air, at dx 4 mm (420 particles): a snapshot and a
// time-series row every 25 steps, between the gas's solves (every 10) or on one.
std::vector<std::string> die_3d_args(const fs::path& output) {
  const fs::path scenario =
      fs::path(GRAINFLOW_SOURCE_DIR) / "data" / "scenarios" / "die_filling_3d.toml";
  return {"simulate",
          "-q",
          "--config",
          scenario.string(),
          "--particles.spacing",
          "0.004",
          "--time.end",
          "0.15",
          "--output.snapshot_interval",
          "0",
          "--output.snapshot_every",
          "25",
          "--output.series_every",
          "25",
          "--solver.threads",
          "1",
          "-o",
          output.string()};
}

const fs::path& full_run_3d() {
  static const fs::path out = [] {
    const fs::path o = scratch() / "full_3d" / "run.h5";
    const auto r = run_grainflow(grainflow::test::quoted_arguments(die_3d_args(o)));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    return o;
  }();
  return out;
}

void check_equal_to_full_run(const fs::path& resumed, const fs::path& full = full_run()) {
  CHECK(test::differing_datasets(full, resumed, "/snapshots").empty());
  CHECK(test::differing_datasets(full, resumed, "/walls").empty());
  CHECK(test::read_text(fs::path(full).replace_extension(".csv")) ==
        test::read_text(fs::path(resumed).replace_extension(".csv")));
  CHECK(test::read_text(fs::path(full).replace_extension(".xmf")) ==
        test::read_text(fs::path(resumed).replace_extension(".xmf")));
  h5::File file(resumed, h5::File::Mode::read);
  CHECK(h5::read_integer_attribute(file.id(), "complete") == 1);
}

}  // namespace

TEST_CASE("a simulate run killed mid-run resumes to the uninterrupted result",
          "[cli][sph][resume]") {
  const fs::path full = full_run();
  const fs::path part = scratch() / "killed" / "run.h5";
  const test::ExitStatus status = signal_mid_run(part, SIGKILL, 12);
  REQUIRE(status.signal == SIGKILL);

  const std::size_t finished = snapshots_in(part);
  CHECK(finished >= 11);
  CHECK(finished < snapshots_in(full));
  for (std::size_t k = 0; k < finished; ++k) {
    INFO("snapshot " << k);
    CHECK(test::differing_datasets(full, part, snapshot_group(k)).empty());
  }
  CHECK(test::same_first_entries(full, part, "/snapshots/time", finished));

  auto resume = simulate_args(part);
  resume.push_back("--resume");
  const auto r = run_grainflow(grainflow::test::quoted_arguments(resume));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  check_equal_to_full_run(part);
  h5::File file(part, h5::File::Mode::read);
  CHECK(h5::read_integer_attribute(file.id(), "resumed") == 1);
}

TEST_CASE("Ctrl-C stops simulate after the current step with the hint to resume",
          "[cli][sph][resume]") {
  const fs::path part = scratch() / "interrupted" / "run.h5";
  const test::ExitStatus status = signal_mid_run(part, SIGINT, 12);
  REQUIRE(status.exited);
  CHECK(status.code == 130);
  const std::string log = test::read_text(scratch() / "interrupted" / "run.log");
  CHECK_THAT(log, Catch::Contains("interrupted at t = "));
  CHECK_THAT(log, Catch::Contains("rerun with --resume"));
  {
    h5::File file(part, h5::File::Mode::read);
    CHECK(h5::read_integer_attribute(file.id(), "complete") == 0);
    const std::size_t n = snapshots_in(part);
    REQUIRE(n >= 11);
    h5::Handle last = h5::open_group(file.id(), snapshot_group(n - 1));
    const std::string trigger = h5::read_string_attribute(last.get(), "trigger");
    CHECK((trigger == "interrupt" || trigger == "schedule"));
  }
  auto resume = simulate_args(part);
  resume.push_back("--resume");
  const auto r = run_grainflow(grainflow::test::quoted_arguments(resume));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  check_equal_to_full_run(part);
}

TEST_CASE("simulate --resume refuses a file of another run and leaves a complete one alone",
          "[cli][sph][resume]") {
  const fs::path full = full_run();
  auto resume = simulate_args(full);
  resume.push_back("--resume");

  auto r = run_grainflow(grainflow::test::quoted_arguments(simulate_args(full, "2")) +
                         " --resume");  // threads: a run-only key
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("is complete (55 snapshots"));
  CHECK_THAT(r.output, Catch::Contains("nothing to resume"));

  r = run_grainflow(grainflow::test::quoted_arguments(resume) + " --material.friction_angle 35");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("material.friction_angle = 35.0"));
  CHECK_THAT(r.output, Catch::Contains("was written with material.friction_angle = 30.0"));

  r = run_grainflow(grainflow::test::quoted_arguments(simulate_args(full, "1", "0.06")) +
                    " --resume");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("was written with time.end = 0.05"));

  // A DIC result or any other grainflow file is not an SPH run to continue.
  const fs::path other = scratch() / "other.h5";
  {
    h5::File file(other, h5::File::Mode::create);
    file.write_header("dic", 1, "");
  }
  r = run_grainflow(grainflow::test::quoted_arguments(simulate_args(other)) + " --resume");
  CHECK(r.exit_code == 3);
  CHECK_THAT(r.output, Catch::Contains(other.string() + ": not an SPH result file"));
}

TEST_CASE("simulate --resume refuses a time series with other columns", "[cli][sph][resume]") {
  // A run of a version whose time series had other columns: appending this version's
  // rows would mix two tables in one file.
  const fs::path part = scratch() / "old_columns" / "run.h5";
  const test::ExitStatus status = signal_mid_run(part, SIGKILL, 12);
  REQUIRE(status.signal == SIGKILL);
  const fs::path csv = fs::path(part).replace_extension(".csv");
  std::string text = test::read_text(csv);
  const std::size_t end = text.find('\n');
  REQUIRE(end != std::string::npos);
  text.replace(0, end,
               "time [s],dt [s],kinetic_energy [J/m],discharged_mass [kg/m],runout [m],"
               "height [m],particles [-],gauge_fill [-],gauge_max_fall_speed [m/s],"
               "gas_max_pressure [Pa]");
  {
    std::ofstream out(csv, std::ios::binary);
    out << text;
  }
  auto resume = simulate_args(part);
  resume.push_back("--resume");
  const auto r = run_grainflow(grainflow::test::quoted_arguments(resume));
  CHECK(r.exit_code == 3);
  CHECK_THAT(r.output, Catch::Contains("its columns are not the ones this version writes"));
  // The series is left as it was.
  CHECK(test::read_text(csv) == text);
}

TEST_CASE("a 3-D run in air killed mid-run resumes to the uninterrupted result",
          "[cli][sph][resume][3d]") {
  const fs::path full = full_run_3d();
  {
    h5::File file(full, h5::File::Mode::read);
    REQUIRE(h5::read_integer_attribute(file.id(), "dimensions") == 3);
    REQUIRE(h5::dataset_dims(file.id(), snapshot_group(1) + "gas_pressure").size() == 3);
  }
  const fs::path part = scratch() / "killed_3d" / "run.h5";
  const test::ExitStatus status = signal_mid_run(part, SIGKILL, 12, die_3d_args(part));
  REQUIRE(status.signal == SIGKILL);
  const std::size_t finished = snapshots_in(part);
  CHECK(finished >= 11);
  CHECK(finished < snapshots_in(full));
  auto resume = die_3d_args(part);
  resume.push_back("--resume");
  const auto r = run_grainflow(grainflow::test::quoted_arguments(resume));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  check_equal_to_full_run(part, full);
}
