// The twin experiment of `grainflow calibrate`: a small column collapse simulated with
// known material parameters, filmed (render) and measured (correlate), then calibrated
// from a wrong start. The recovered values must lie near the truth and the truth within
// their reported uncertainty; a calibration stopped by its evaluation budget and resumed
// must end bit for bit where the uninterrupted one does.

#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "grainflow/common/h5.h"
#include "run_program.h"

namespace fs = std::filesystem;
namespace h5 = grainflow::h5;

namespace {

constexpr double kTrueFriction = 32.0;  // material.friction_angle of data/calibrate/column.toml
constexpr double kTrueWall = 0.45;      // its walls.friction

std::vector<double> dataset(const fs::path& file, const std::string& name) {
  auto f = h5::open_grainflow_file(file, "calibration");
  return h5::read_dataset<double>(f.id(), name).data;
}

}  // namespace

TEST_CASE("calibrate recovers the friction angle and the floor's friction of a twin run",
          "[calibrate]") {
  // The README's commands, word for word, in a folder that sees the bundled data/ as the
  // repository root does.
  const fs::path dir = grainflow::test::process_scratch("grainflow_calibrate_test");
  fs::create_directory_symlink(fs::path(GRAINFLOW_SOURCE_DIR) / "data", dir / "data");
  const auto run = [&dir](const std::string& arguments) {
    return grainflow::test::run_shell("cd '" + dir.string() + "' && '" + GRAINFLOW_BINARY + "' " +
                                      arguments + " 2>&1");
  };
  auto r = run("simulate -q --config data/calibrate/column.toml -o twin/truth.h5");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  r =
      run("render -q twin/truth.h5 --camera.width 420 --camera.height 100 --scale 0.5 "
          "--camera.origin 10,90 --fps 100 --time.start 0.04 -n 11 -o 'twin/f_%02d.png' "
          "--truth twin/truth_field.h5");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  r =
      run("correlate -q --images 'twin/f_%02d.png' --facet 24 --step 12 --scale 0.5 "
          "--camera.origin 10,90 --fps 100 --camera.y_axis up --camera.start_time 0.04 "
          "-o twin/dic.h5");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  r = run("calibrate --config data/calibrate/calibrate.toml -o twin/cal.h5");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  std::printf("%s", r.output.c_str());
  const fs::path twin = dir / "twin";
  const auto best = dataset(twin / "cal.h5", "/result/best");
  const auto sigma = dataset(twin / "cal.h5", "/result/sigma");
  REQUIRE(best.size() == 2);
  REQUIRE(sigma.size() == 2);
  std::printf(
      "recovered friction angle %.3f +- %.3f deg (truth %.1f), wall friction %.4f +- "
      "%.4f (truth %.2f)\n",
      best[0], sigma[0], kTrueFriction, best[1], sigma[1], kTrueWall);
  CHECK(std::abs(best[0] - kTrueFriction) < 1.0);
  CHECK(std::abs(best[1] - kTrueWall) < 0.03);
  CHECK(std::abs(best[0] - kTrueFriction) < 2 * sigma[0]);
  CHECK(std::abs(best[1] - kTrueWall) < 2 * sigma[1]);
  CHECK(fs::exists(twin / "cal_best.h5"));
  CHECK(fs::file_size(twin / "cal_objective.png") > 1000);

  // The best run's file is a simulation `compare` reads.
  r = run("compare -q --dic twin/dic.h5 --sph twin/cal_best.h5 -o twin/cmp.h5");
  INFO(r.output);
  CHECK(r.exit_code == 0);

  // Stopped by its budget, then resumed with the full one: bit for bit the uninterrupted
  // calibration.
  {
    r =
        run("calibrate --config data/calibrate/calibrate.toml -o twin/part.h5 "
            "--optimiser.max_evaluations 8");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    CHECK_THAT(r.output, Catch::Contains("not converged after 8 evaluations"));
    r = run("calibrate --config data/calibrate/calibrate.toml -o twin/part.h5 --resume");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    CHECK_THAT(r.output, Catch::Contains("8 replayed"));
    for (const char* name :
         {"/result/best", "/result/sigma", "/result/correlation", "/result/stage_rmse",
          "/result/profile_objective", "/evaluations/parameters", "/evaluations/objective"}) {
      INFO(name);
      const auto a = dataset(twin / "cal.h5", name);
      const auto b = dataset(twin / "part.h5", name);
      REQUIRE(a.size() == b.size());
      for (std::size_t i = 0; i < a.size(); ++i) {
        if (std::isnan(a[i]))
          CHECK(std::isnan(b[i]));
        else
          CHECK(a[i] == b[i]);  // bit for bit
      }
    }
    // A finished calibration is left as it is.
    r = run("calibrate --config data/calibrate/calibrate.toml -o twin/part.h5 --resume");
    CHECK(r.exit_code == 0);
    CHECK_THAT(r.output, Catch::Contains("nothing to resume"));
  }
}
