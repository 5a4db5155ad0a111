// Repeated runs of the program give the same bits. `grainflow correlate` with the same
// FFT plans (a shared FFTW wisdom file): two runs with one thread, and one with two,
// write bit-identical field and pair stacks; every facet is correlated on its own and the
// steps after the facet loop are serial, so the thread count does not enter. `grainflow
// simulate` with one and with two threads writes bit-identical snapshots and time series
// (the solver's gather loops sum in a fixed neighbour order; sph_determinism_test checks
// the solver itself).

#include <cstdlib>

#include <catch2/catch.hpp>
#include <filesystem>

#include "background_program.h"
#include "h5_compare.h"
#include "run_program.h"

namespace fs = std::filesystem;
using namespace grainflow;
using test::run_grainflow;

namespace {

const fs::path& scratch() {
  static const fs::path dir = [] {
    const fs::path d = grainflow::test::process_scratch("grainflow_determinism_test");
    // Idle OpenMP threads sleep instead of spinning, so that two threads on a busy
    // machine do not slow each other down.
    setenv("OMP_WAIT_POLICY", "passive", 1);
    return d;
  }();
  return dir;
}

std::string quoted(const fs::path& p) {
  return std::string(1, '\'').append(p.string()).append(1, '\'');
}

}  // namespace

TEST_CASE("correlate gives the same bits run after run and with 1 or 2 threads",
          "[cli][dic][determinism]") {
  const fs::path images = scratch() / "img" / "f_%03d.png";
  auto r =
      run_grainflow("synth -q --config " +
                    quoted(fs::path(GRAINFLOW_SOURCE_DIR) / "data" / "synth" / "shear_band.toml") +
                    " --image.width 192 --image.height 160 --image.frames 6"
                    " --motion.plug_width 60 --motion.band_width 20 --output.images " +
                    quoted(images) + " --output.truth " + quoted(scratch() / "img" / "truth.h5"));
  REQUIRE(r.exit_code == 0);
  const std::string common = "correlate -q --images " + quoted(images) +
                             " --facet 32 --step 8 --correlation.search_margin 48"
                             " --run.fft_wisdom " +
                             quoted(scratch() / "plans.wisdom");
  for (const auto& [name, threads] : {std::pair<const char*, int>{"a", 1}, {"b", 1}, {"c", 2}}) {
    r = run_grainflow(common + " --run.threads " + std::to_string(threads) + " -o " +
                      quoted(scratch() / (std::string(name) + ".h5")));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
  }
  const fs::path a = scratch() / "a.h5", b = scratch() / "b.h5", c = scratch() / "c.h5";
  CHECK(test::differing_datasets(a, b, "/fields").empty());
  CHECK(test::differing_datasets(a, b, "/stages").empty());
  CHECK(test::differing_datasets(a, c, "/fields").empty());
  CHECK(test::differing_datasets(a, c, "/stages").empty());
}

TEST_CASE("simulate gives the same bits with 1 or 2 threads", "[cli][sph][determinism]") {
  const fs::path scenario =
      fs::path(GRAINFLOW_SOURCE_DIR) / "data" / "scenarios" / "column_collapse.toml";
  const std::string common = "simulate -q --config " + quoted(scenario) +
                             " --particles.spacing 0.0025 --column.width 0.1"
                             " --column.height 0.1 --time.end 0.02"
                             " --output.snapshot_interval 0.002 --output.series_every 5";
  for (const int threads : {1, 2}) {
    const auto r = run_grainflow(common + " --solver.threads " + std::to_string(threads) + " -o " +
                                 quoted(scratch() / ("sph" + std::to_string(threads)) / "run.h5"));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
  }
  const fs::path one = scratch() / "sph1" / "run.h5", two = scratch() / "sph2" / "run.h5";
  CHECK(test::differing_datasets(one, two, "/snapshots").empty());
  CHECK(test::read_text(scratch() / "sph1" / "run.csv") ==
        test::read_text(scratch() / "sph2" / "run.csv"));
}
