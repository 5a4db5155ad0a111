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
#include <fstream>
#include <string>
#include <vector>

#include "grainflow/common/h5.h"
#include "run_program.h"

namespace fs = std::filesystem;
namespace h5 = grainflow::h5;
using grainflow::test::run_grainflow;

namespace {

constexpr double kTrueFriction = 32.0;  // material.friction_angle [deg]
constexpr double kTrueWall = 0.45;      // walls.friction [-]

// A 2-D column 60 x 40 mm on a 200 mm floor at 4 mm spacing (150 particles), stiffness
// scaled by 0.01, collapsing for 0.16 s: the front slides far enough along the floor
// for the floor's friction to shape the velocity field.
std::string scenario_text() {
  char text[1024];
  std::snprintf(text, sizeof text, R"([scenario]
type = "column_collapse"
[particles]
spacing = 0.004
[material]
density = 1540.0
bulk_modulus = 15e6
shear_modulus = 7e6
friction_angle = %.17g
stiffness_scale = 0.01
[walls]
friction = %.17g
[column]
width = 0.06
height = 0.04
floor_length = 0.2
[time]
end = 0.16
[solver]
threads = 1
[output]
file = "truth.h5"
snapshot_interval = 0.01
)",
                kTrueFriction, kTrueWall);
  return text;
}

std::string calibration_text(const fs::path& dir, int budget) {
  return "[scenario]\nfile = \"" + (dir / "scenario.toml").string() +
         "\"\n[measurement]\nfile = \"" + (dir / "dic.h5").string() +
         "\"\n[optimiser]\nmax_evaluations = " + std::to_string(budget) +
         "\ntolerance = 0.01\n[uncertainty]\nprofile_points = 5\n"
         "[[parameters]]\nkey = \"material.friction_angle\"\nlower = 20.0\nupper = 40.0\n"
         "start = 24.0\n"
         "[[parameters]]\nkey = \"walls.friction\"\nlower = 0.1\nupper = 0.8\nstart = 0.3\n";
}

void write(const fs::path& path, const std::string& text) {
  std::ofstream(path) << text;
}

std::vector<double> dataset(const fs::path& file, const std::string& name) {
  auto f = h5::open_grainflow_file(file, "calibration");
  return h5::read_dataset<double>(f.id(), name).data;
}

}  // namespace

TEST_CASE("calibrate recovers the friction angle and the floor's friction of a twin run",
          "[calibrate]") {
  const fs::path dir = grainflow::test::process_scratch("grainflow_calibrate_test");
  std::string d = "'";
  d += dir.string();
  d += "/";
  write(dir / "scenario.toml", scenario_text());
  auto r = run_grainflow("simulate -q -c " + d + "scenario.toml' -o " + d + "truth.h5'");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  // 0.5 mm/px: the 200 mm floor is 400 px, the column's foot at pixel (10, 90).
  const std::string camera = " --scale 0.5 --camera.origin 10,90 --fps 100 ";
  r = run_grainflow("render -q " + d + "truth.h5' --camera.width 420 --camera.height 100" +
                    camera + "--time.start 0.04 -n 11 -o " + d + "f_%02d.png' --truth " + d +
                    "truth_field.h5'");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  r = run_grainflow("correlate -q --images " + d + "f_%02d.png' --facet 24 --step 12" + camera +
                    "--camera.y_axis up --camera.start_time 0.04 -o " + d + "dic.h5'");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);

  write(dir / "cal.toml", calibration_text(dir, 100));
  r = run_grainflow("calibrate -c " + d + "cal.toml' -o " + d + "cal.h5'");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  std::printf("%s", r.output.c_str());
  const auto best = dataset(dir / "cal.h5", "/result/best");
  const auto sigma = dataset(dir / "cal.h5", "/result/sigma");
  REQUIRE(best.size() == 2);
  REQUIRE(sigma.size() == 2);
  std::printf("recovered friction angle %.3f +- %.3f deg (truth %.1f), wall friction %.4f +- "
              "%.4f (truth %.2f)\n",
              best[0], sigma[0], kTrueFriction, best[1], sigma[1], kTrueWall);
  CHECK(std::abs(best[0] - kTrueFriction) < 1.0);
  CHECK(std::abs(best[1] - kTrueWall) < 0.03);
  CHECK(std::abs(best[0] - kTrueFriction) < 2 * sigma[0]);
  CHECK(std::abs(best[1] - kTrueWall) < 2 * sigma[1]);
  CHECK(fs::exists(dir / "cal_best.h5"));
  CHECK(fs::file_size(dir / "cal_objective.png") > 1000);

  // The best run's file is a simulation `compare` reads.
  r = run_grainflow("compare -q --dic " + d + "dic.h5' --sph " + d + "cal_best.h5' -o " + d +
                    "cmp.h5'");
  INFO(r.output);
  CHECK(r.exit_code == 0);

  // Stopped by its budget, then resumed with the full one: bit for bit the uninterrupted
  // calibration.
  {
    write(dir / "cal_part.toml", calibration_text(dir, 8));
    r = run_grainflow("calibrate -c " + d + "cal_part.toml' -o " + d + "part.h5'");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    CHECK_THAT(r.output, Catch::Contains("not converged after 8 evaluations"));
    r = run_grainflow("calibrate -c " + d + "cal.toml' -o " + d + "part.h5' --resume");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    CHECK_THAT(r.output, Catch::Contains("replayed"));
    for (const char* name : {"/result/best", "/result/sigma", "/result/correlation",
                             "/result/stage_rmse", "/result/profile_objective",
                             "/evaluations/parameters", "/evaluations/objective"}) {
      INFO(name);
      const auto a = dataset(dir / "cal.h5", name);
      const auto b = dataset(dir / "part.h5", name);
      REQUIRE(a.size() == b.size());
      for (std::size_t i = 0; i < a.size(); ++i) {
        if (std::isnan(a[i]))
          CHECK(std::isnan(b[i]));
        else
          CHECK(a[i] == b[i]);  // bit for bit
      }
    }
    // A finished calibration is left as it is.
    r = run_grainflow("calibrate -c " + d + "cal.toml' -o " + d + "part.h5' --resume");
    CHECK(r.exit_code == 0);
    CHECK_THAT(r.output, Catch::Contains("nothing to resume"));
  }
}
