// `grainflow correlate --resume`: a run killed with SIGKILL leaves a file that opens and
// holds every finished pair; resumed, it ends bit for bit equal to an uninterrupted run
// (every field stack, the pair stacks, the CSV files and the XDMF sidecar). A file that
// does not belong to the run is refused with the documented exit code and a message that
// names the key or the file.

#include <catch2/catch.hpp>
#include <filesystem>

#include "background_program.h"
#include "grainflow/common/h5.h"
#include "grainflow/dic/result_file.h"
#include "grainflow/dic/result_reader.h"
#include "grainflow/dic/tracking_file.h"
#include "h5_compare.h"
#include "run_program.h"

namespace fs = std::filesystem;
using namespace grainflow;
using test::run_grainflow;

namespace {

const fs::path& scratch() {
  static const fs::path dir = grainflow::test::process_scratch("grainflow_correlate_resume_test");
  return dir;
}

constexpr int kFrames = 30;

// 30 frames of a translating speckle pattern, made once.
const fs::path& series() {
  static const fs::path pattern = [] {
    const fs::path p = scratch() / "img" / "f_%03d.png";
    const auto r =
        run_grainflow("synth -q --motion translation --ux 0.3 --uy -0.1 --frames " +
                      std::to_string(kFrames) + " --image.width 160 --image.height 160 -o '" +
                      p.string() + "' --truth '" + (scratch() / "img" / "truth.h5").string() + "'");
    REQUIRE(r.exit_code == 0);
    return p;
  }();
  return pattern;
}

// The run's arguments. The search margin makes 128 px FFT windows, a size for which
// FFTW's measured plans vary between processes: the resumed run must restore the
// first run's plans from the file to repeat its bits.
std::vector<std::string> correlate_args(const fs::path& output, const std::string& facet = "32",
                                        const std::string& threads = "1") {
  return {"correlate",
          "-q",
          "--images",
          series().string(),
          "--facet",
          facet,
          "--step",
          "16",
          "--correlation.search_margin",
          "48",
          "--run.threads",
          threads,
          "--csv",
          "-o",
          output.string()};
}

// The uninterrupted run, made once; its FFT plans go to a wisdom file that the run to be
// killed loads, so that both use the same plans.
const fs::path& full_run() {
  static const fs::path out = [] {
    const fs::path o = scratch() / "full" / "run.h5";
    auto args = correlate_args(o);
    args.insert(args.end(), {"--run.fft_wisdom", (scratch() / "plans.wisdom").string()});
    const auto r = run_grainflow(grainflow::test::quoted_arguments(args));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    return o;
  }();
  return out;
}

const char* const kFields[] = {"u",    "v",          "vx",     "vy",        "dudx", "dudy",
                               "dvdx", "dvdy",       "exx",    "eyy",       "exy",  "vorticity",
                               "zncc", "peak_ratio", "status", "iterations", "shape_order"};

}  // namespace

TEST_CASE("a correlate run killed mid-run resumes to the uninterrupted result",
          "[cli][dic][resume]") {
  const fs::path full = full_run();
  const fs::path part = scratch() / "part" / "run.h5";
  fs::create_directories(part.parent_path());
  auto args = correlate_args(part);
  args.insert(args.end(), {"--run.fft_wisdom", (scratch() / "plans.wisdom").string()});
  const pid_t pid = test::start_grainflow(args, scratch() / "part.log");
  REQUIRE(pid > 0);
  // Pair 3's CSV is written after pair 3 is flushed to the file: kill then.
  const bool started = test::wait_until([&] { return fs::exists(dic::pair_csv_path(part, 3)); },
                                        std::chrono::seconds(60));
  kill(pid, SIGKILL);
  const test::ExitStatus status = test::wait_for_exit(pid);
  REQUIRE(started);
  REQUIRE(status.signal == SIGKILL);  // killed mid-run, not finished before

  std::size_t finished = 0;
  {
    const dic::DicResultReader killed(part);
    finished = killed.pairs();
    CHECK_FALSE(killed.complete());
  }
  CHECK(finished >= 4);
  CHECK(finished < static_cast<std::size_t>(kFrames - 1));
  for (const char* name : kFields) {
    INFO(name);
    CHECK(test::same_first_entries(full, part, std::string("/fields/") + name, finished));
  }
  CHECK(test::same_first_entries(full, part, "/stages/time", finished));

  // Resumed without the wisdom file: the plans come from the result file.
  auto resume = correlate_args(part);
  resume.push_back("--resume");
  const auto r = run_grainflow(grainflow::test::quoted_arguments(resume));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("of them now"));
  CHECK(test::differing_datasets(full, part, "/fields").empty());
  CHECK(test::differing_datasets(full, part, "/stages").empty());
  CHECK(test::differing_datasets(full, part, "/grid").empty());
  {
    h5::File file(part, h5::File::Mode::read);
    CHECK(h5::read_integer_attribute(file.id(), "complete") == 1);
    CHECK(h5::read_integer_attribute(file.id(), "resumed") == 1);
  }
  for (std::size_t k = 0; k + 1 < static_cast<std::size_t>(kFrames); ++k) {
    INFO("pair " << k);
    CHECK(test::read_text(dic::pair_csv_path(full, k)) ==
          test::read_text(dic::pair_csv_path(part, k)));
  }
  CHECK(test::read_text(scratch() / "full" / "run.xmf") ==
        test::read_text(scratch() / "part" / "run.xmf"));
}

TEST_CASE("resume drops an entry beyond the last finished pair", "[cli][dic][resume]") {
  const fs::path full = full_run();
  const fs::path cut = scratch() / "cut" / "run.h5";
  fs::create_directories(cut.parent_path());
  fs::copy_file(full, cut, fs::copy_options::overwrite_existing);
  for (std::size_t k = 0; k < 20; ++k)
    fs::copy_file(dic::pair_csv_path(full, k), dic::pair_csv_path(cut, k),
                  fs::copy_options::overwrite_existing);
  {
    // As a kill leaves it: 20 finished pairs, /fields/u one entry further (garbage), the
    // run not complete.
    h5::File file(cut, h5::File::Mode::read_write);
    h5::write_attribute(file.id(), "complete", std::int64_t{0});
    h5::Stack<double>::open(file.id(), "/stages/time").truncate(20);
    auto u = h5::Stack<float>::open(file.id(), "/fields/u");
    u.truncate(20);
    const std::vector<float> junk(u.frame_size(), 1e30f);
    u.append(junk.data());
  }
  auto resume = correlate_args(cut);
  resume.push_back("--resume");
  const auto r = run_grainflow(grainflow::test::quoted_arguments(resume));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("(29 pairs, 9 of them now"));
  CHECK(test::differing_datasets(full, cut, "/fields").empty());
  CHECK(test::differing_datasets(full, cut, "/stages").empty());
}

TEST_CASE("resume continues a file written before the shape order was recorded",
          "[cli][dic][resume]") {
  const fs::path full = full_run();
  const fs::path old = scratch() / "old" / "run.h5";
  fs::create_directories(old.parent_path());
  fs::copy_file(full, old, fs::copy_options::overwrite_existing);
  for (std::size_t k = 0; k < 20; ++k)
    fs::copy_file(dic::pair_csv_path(full, k), dic::pair_csv_path(old, k),
                  fs::copy_options::overwrite_existing);
  {
    // 20 finished pairs and no /fields/shape_order, as the version before wrote them.
    h5::File file(old, h5::File::Mode::read_write);
    h5::write_attribute(file.id(), "complete", std::int64_t{0});
    h5::Stack<double>::open(file.id(), "/stages/time").truncate(20);
    REQUIRE(H5Ldelete(file.id(), "/fields/shape_order", H5P_DEFAULT) >= 0);
  }
  auto resume = correlate_args(old);
  resume.push_back("--resume");
  const auto r = run_grainflow(grainflow::test::quoted_arguments(resume));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  // The finished pairs were first order wherever IC-GN iterated: the rebuilt stack is the
  // uninterrupted run's.
  CHECK(test::differing_datasets(full, old, "/fields").empty());
}

TEST_CASE("resume refuses a file of another run and leaves a complete one alone",
          "[cli][dic][resume]") {
  const fs::path full = full_run();
  auto resume = correlate_args(full);
  resume.push_back("--resume");

  auto r = run_grainflow(grainflow::test::quoted_arguments(correlate_args(full, "32", "2")) +
                         " --resume");  // threads: a run-only key
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("is complete (29 pairs): nothing to resume"));
  {
    h5::File file(full, h5::File::Mode::read);
    CHECK(h5::read_integer_attribute(file.id(), "resumed") == 0);  // untouched
  }

  r = run_grainflow(grainflow::test::quoted_arguments(correlate_args(full, "24")) + " --resume");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("facet.width = 24"));
  CHECK_THAT(r.output, Catch::Contains("was written with facet.width = 32"));

  r = run_grainflow(grainflow::test::quoted_arguments(resume) + " --validation.median_test false");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("validation.median_test = true"));

  const fs::path truth = scratch() / "img" / "truth.h5";  // a grainflow file, not DIC
  r = run_grainflow(grainflow::test::quoted_arguments(correlate_args(truth)) + " --resume");
  CHECK(r.exit_code == 3);
  CHECK_THAT(r.output, Catch::Contains(truth.string() + ": not a DIC result file"));

  const fs::path garbage = scratch() / "garbage.h5";
  std::ofstream(garbage) << "not HDF5 at all";
  r = run_grainflow(grainflow::test::quoted_arguments(correlate_args(garbage)) + " --resume");
  CHECK(r.exit_code == 3);
  CHECK_THAT(r.output, Catch::Contains(garbage.string()));

  const fs::path missing = scratch() / "fresh" / "run.h5";  // no file yet: a new run
  r = run_grainflow(grainflow::test::quoted_arguments(correlate_args(missing)) + " --resume");
  CHECK(r.exit_code == 0);
  CHECK(fs::exists(missing));
}

namespace {

// The Lagrangian mode with seeding, its state saved every 4 stages.
std::vector<std::string> tracking_args(const fs::path& output) {
  return {"correlate",
          "-q",
          "--mode",
          "lagrangian",
          "--images",
          series().string(),
          "--facet",
          "21",
          "--step",
          "8",
          "--tracking.seed",
          "true",
          "--tracking.seed_every",
          "3",
          "--tracking.seed_gap",
          "0.5",
          "--tracking.seed_min_facets",
          "2",
          "--run.checkpoint_every",
          "4",
          "--run.threads",
          "1",
          "--csv",
          "-o",
          output.string()};
}

}  // namespace

TEST_CASE("a Lagrangian run killed mid-run resumes from its saved state to the uninterrupted "
          "result",
          "[cli][dic][resume][lagrangian]") {
  const fs::path full = scratch() / "track_full" / "run.h5";
  auto args = tracking_args(full);
  args.insert(args.end(), {"--run.fft_wisdom", (scratch() / "tracking.wisdom").string()});
  auto r = run_grainflow(grainflow::test::quoted_arguments(args));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_FALSE(fs::exists(dic::TrackingResultWriter::state_path(full)));  // gone once complete

  const fs::path part = scratch() / "track_part" / "run.h5";
  fs::create_directories(part.parent_path());
  args = tracking_args(part);
  args.insert(args.end(), {"--run.fft_wisdom", (scratch() / "tracking.wisdom").string()});
  const pid_t pid = test::start_grainflow(args, scratch() / "track_part.log");
  REQUIRE(pid > 0);
  const bool started = test::wait_until([&] { return fs::exists(dic::stage_csv_path(part, 13)); },
                                        std::chrono::seconds(60));
  kill(pid, SIGKILL);
  const test::ExitStatus status = test::wait_for_exit(pid);
  REQUIRE(started);
  REQUIRE(status.signal == SIGKILL);
  const fs::path state = dic::TrackingResultWriter::state_path(part);
  REQUIRE(fs::exists(state));
  {
    const dic::DicResultReader killed(part);
    CHECK_FALSE(killed.complete());
    CHECK(killed.pairs() >= 14);
    CHECK(killed.pairs() < static_cast<std::size_t>(kFrames));
  }

  // Without its saved state the file cannot go on; a state of another run is refused.
  const fs::path kept = scratch() / "track_state.h5";
  fs::copy_file(state, kept, fs::copy_options::overwrite_existing);
  fs::remove(state);
  auto resume = tracking_args(part);
  resume.push_back("--resume");
  r = run_grainflow(grainflow::test::quoted_arguments(resume));
  CHECK(r.exit_code == 3);
  CHECK_THAT(r.output, Catch::Contains("no saved tracking state"));
  {
    // A saved state whose result file was created at another time.
    h5::File f(state, h5::File::Mode::create);
    f.write_header("dic_tracking_state", 1, "");
    h5::write_attribute(f.id(), "result_created", std::string("1999-01-01T00:00:00Z"));
    h5::write_attribute(f.id(), "stages", std::int64_t{4});
  }
  r = run_grainflow(grainflow::test::quoted_arguments(resume));
  CHECK(r.exit_code == 3);
  CHECK_THAT(r.output, Catch::Contains("the saved state of another run"));
  fs::copy_file(kept, state, fs::copy_options::overwrite_existing);

  // Resumed without the wisdom file (the plans come from the result file): every stack,
  // every generation, the CSV files and the sidecar as the uninterrupted run wrote them.
  r = run_grainflow(grainflow::test::quoted_arguments(resume));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("of them now"));
  CHECK_FALSE(fs::exists(state));
  for (const char* group : {"/fields", "/stages", "/grid", "/generations"}) {
    INFO(group);
    CHECK(test::differing_datasets(full, part, group).empty());
  }
  {
    h5::File file(part, h5::File::Mode::read);
    CHECK(h5::read_integer_attribute(file.id(), "complete") == 1);
    CHECK(h5::read_integer_attribute(file.id(), "resumed") == 1);
    CHECK(h5::exists(file.id(), "/generations/1"));
  }
  for (std::size_t k = 0; k < static_cast<std::size_t>(kFrames); ++k) {
    INFO("stage " << k);
    CHECK(test::read_text(dic::stage_csv_path(full, k)) ==
          test::read_text(dic::stage_csv_path(part, k)));
  }
  CHECK(test::read_text(scratch() / "track_full" / "run.xmf") ==
        test::read_text(scratch() / "track_part" / "run.xmf"));

  // A complete file is left alone.
  r = run_grainflow(grainflow::test::quoted_arguments(resume));
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("is complete (30 stages): nothing to resume"));
}

// Killed before its first checkpoint there is no state to go on from: `--resume` tracks
// again from the first frame into the same file, as the Eulerian mode starts a file with
// no finished pair again, so that one command line serves every restart.
TEST_CASE("a Lagrangian run killed before its first checkpoint starts again with --resume",
          "[cli][dic][resume][lagrangian]") {
  const fs::path wisdom = scratch() / "early.wisdom";
  auto with_late_checkpoint = [&](const fs::path& output) {
    auto args = tracking_args(output);
    for (std::size_t i = 0; i + 1 < args.size(); ++i) {
      if (args[i] == "--run.checkpoint_every")
        args[i + 1] = "100";
    }
    args.insert(args.end(), {"--run.fft_wisdom", wisdom.string()});
    return args;
  };
  const fs::path full = scratch() / "early_full" / "run.h5";
  auto r = run_grainflow(grainflow::test::quoted_arguments(with_late_checkpoint(full)));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);

  const fs::path part = scratch() / "early_part" / "run.h5";
  fs::create_directories(part.parent_path());
  const pid_t pid = test::start_grainflow(with_late_checkpoint(part), scratch() / "early.log");
  REQUIRE(pid > 0);
  const bool started = test::wait_until([&] { return fs::exists(dic::stage_csv_path(part, 5)); },
                                        std::chrono::seconds(60));
  kill(pid, SIGKILL);
  const test::ExitStatus status = test::wait_for_exit(pid);
  REQUIRE(started);
  REQUIRE(status.signal == SIGKILL);
  REQUIRE_FALSE(fs::exists(dic::TrackingResultWriter::state_path(part)));

  auto resume = with_late_checkpoint(part);
  resume.push_back("--resume");
  r = run_grainflow(grainflow::test::quoted_arguments(resume));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  for (const char* group : {"/fields", "/stages", "/grid", "/generations"}) {
    INFO(group);
    CHECK(test::differing_datasets(full, part, group).empty());
  }
  h5::File file(part, h5::File::Mode::read);
  CHECK(h5::read_integer_attribute(file.id(), "complete") == 1);
  CHECK(h5::dataset_dims(file.id(), "/stages/time")[0] == static_cast<hsize_t>(kFrames));
}

TEST_CASE("Ctrl-C stops a Lagrangian run after the current stage with its state saved",
          "[cli][dic][resume][lagrangian]") {
  const fs::path part = scratch() / "track_interrupted" / "run.h5";
  fs::create_directories(part.parent_path());
  const fs::path log = scratch() / "track_interrupted" / "run.log";
  const pid_t pid = test::start_grainflow(tracking_args(part), log);
  REQUIRE(pid > 0);
  const bool started = test::wait_until([&] { return fs::exists(dic::stage_csv_path(part, 5)); },
                                        std::chrono::seconds(60));
  kill(pid, SIGINT);
  const test::ExitStatus status = test::wait_for_exit(pid);
  REQUIRE(started);
  REQUIRE(status.exited);
  CHECK(status.code == 130);
  CHECK_THAT(test::read_text(log), Catch::Contains("--resume goes on"));
  std::size_t finished = 0;
  {
    const dic::DicResultReader stopped(part);
    finished = stopped.pairs();
    CHECK_FALSE(stopped.complete());
  }
  {
    // Saved at the stage the run stopped after: nothing is tracked twice.
    h5::File state(dic::TrackingResultWriter::state_path(part), h5::File::Mode::read);
    CHECK(h5::read_integer_attribute(state.id(), "stages") ==
          static_cast<std::int64_t>(finished));
  }
  auto resume = tracking_args(part);
  resume.push_back("--resume");
  const auto r = run_grainflow(grainflow::test::quoted_arguments(resume));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output,
             Catch::Contains(std::to_string(kFrames - static_cast<int>(finished)) + " of them now"));
}
