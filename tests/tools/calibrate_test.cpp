// The twin experiment of `grainflow calibrate`: a small column collapse simulated with
// known material parameters, filmed (render) and measured (correlate), then calibrated
// from a wrong start. The recovered values must lie near the truth and the truth within
// their reported uncertainty; a calibration stopped by its evaluation budget and resumed
// must end bit for bit where the uninterrupted one does; the image noise's part of the
// uncertainty must grow with the noise.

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
  // The bundled paper A files (docs/validation.md, "Paper A's rig") stay valid: the scenario
  // runs, and the calibration, whose keys are checked first, stops at its missing film.
  auto r = run("simulate -q --config data/calibrate/paper_a_die.toml --time.end 0.0005 "
               "-o paper_a/truth.h5");
  INFO(r.output);
  CHECK(r.exit_code == 0);
  r = run("calibrate --config data/calibrate/paper_a.toml -o paper_a/cal.h5");
  INFO(r.output);
  CHECK(r.exit_code == 3);
  CHECK_THAT(r.output, Catch::Contains("paper_a/dic.h5"));
  r = run("simulate -q --config data/calibrate/column.toml -o twin/truth.h5");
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
  // The uncertainty's two parts: σ² is their sum, and the 1 % image noise's part is small
  // against the residual's (docs/validation.md: 0.023° against 1.24°).
  const auto sigma_residual = dataset(twin / "cal.h5", "/result/sigma_residual");
  const auto sigma_noise = dataset(twin / "cal.h5", "/result/sigma_measurement");
  REQUIRE(sigma_residual.size() == 2);
  REQUIRE(sigma_noise.size() == 2);
  for (std::size_t k = 0; k < 2; ++k) {
    CHECK(sigma[k] * sigma[k] ==
          Approx(sigma_residual[k] * sigma_residual[k] + sigma_noise[k] * sigma_noise[k])
              .epsilon(1e-12));
    CHECK(sigma_noise[k] > 0);
    CHECK(sigma_noise[k] < 0.2 * sigma_residual[k]);
  }
  CHECK(fs::exists(twin / "cal_best.h5"));
  CHECK(fs::file_size(twin / "cal_objective.png") > 1000);

  // The best run's file is a simulation `compare` reads.
  r = run("compare -q --dic twin/dic.h5 --sph twin/cal_best.h5 -o twin/cmp.h5");
  INFO(r.output);
  CHECK(r.exit_code == 0);

  // Named regions in the objective, each weighing alike: Σ_s Σ_r (RMSE_s,r / V_s,r)². One
  // region around the whole grid gives the plain objective to the bit; two halves of the
  // column give the sum checked here from compare's per-region metrics of the same first
  // run and the measured RMS speed in each half, read from the DIC file.
  {
    const std::string one = " --optimiser.max_evaluations 1 --uncertainty.profile_points 0";
    r = run("calibrate -q --config data/calibrate/calibrate.toml -o twin/whole.h5" + one +
            " --region.boxes all=-1,-1,1,1");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    const double plain = dataset(twin / "cal.h5", "/evaluations/objective")[0];
    CHECK(dataset(twin / "whole.h5", "/evaluations/objective")[0] == plain);
    const std::string halves = " --region.boxes left=0,0,0.03,0.05,right=0.03,0,0.2,0.05";
    r = run("calibrate -q --config data/calibrate/calibrate.toml -o twin/halves.h5" + one + halves);
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    const double with_regions = dataset(twin / "halves.h5", "/evaluations/objective")[0];
    // BOBYQA's first point: the start moved to a trust radius from the bounds (25 deg).
    const auto first = dataset(twin / "halves.h5", "/evaluations/parameters");
    REQUIRE(first.size() == 2);
    char values[160];
    std::snprintf(values, sizeof values, " --material.friction_angle %.17g --walls.friction %.17g",
                  first[0], first[1]);
    r = run("simulate -q --config data/calibrate/column.toml" + std::string(values) +
            " -o twin/start.h5");
    REQUIRE(r.exit_code == 0);
    r =
        run("compare -q --dic twin/dic.h5 --sph twin/start.h5 -o twin/cmp_start.h5 "
            "--filter.min_fraction 0.9" +
            halves);
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    auto cmp = h5::open_grainflow_file(twin / "cmp_start.h5", "compare");
    auto dic = h5::open_grainflow_file(twin / "dic.h5", "dic");
    const auto xm = h5::read_dataset<double>(cmp.id(), "/grid/x_m").data;
    const auto ym = h5::read_dataset<double>(cmp.id(), "/grid/y_m").data;
    const auto vx = h5::read_dataset<float>(dic.id(), "/fields/vx");
    const auto vy = h5::read_dataset<float>(dic.id(), "/fields/vy").data;
    const auto status = h5::read_dataset<std::uint8_t>(dic.id(), "/fields/status").data;
    const std::size_t stages = vx.dims[0], n = xm.size();
    double expected = 0;
    for (const char* name : {"left", "right"}) {
      const double x0 = name[0] == 'l' ? 0.0 : 0.03, x1 = name[0] == 'l' ? 0.03 : 0.2;
      const auto mx = h5::read_dataset<double>(cmp.id(), std::string("/regions/") + name + "/vx");
      const auto my = h5::read_dataset<double>(cmp.id(), std::string("/regions/") + name + "/vy");
      REQUIRE(mx.dims[0] == stages);
      for (std::size_t s = 0; s < stages; ++s) {
        double sum = 0;
        std::size_t count = 0;
        for (std::size_t i = 0; i < n; ++i) {
          const std::uint8_t code = status[s * n + i];
          if ((code != 0 && code != 5 && code != 7) || xm[i] < x0 || xm[i] > x1 || ym[i] < 0 ||
              ym[i] > 0.05)
            continue;
          sum += std::pow(vx.data[s * n + i], 2) + std::pow(vy[s * n + i], 2);
          ++count;
        }
        REQUIRE(count > 0);
        const double speed = std::sqrt(sum / static_cast<double>(count));
        const double rmse = std::hypot(mx.data[s * 8 + 3], my.data[s * 8 + 3]);
        expected += mx.data[s * 8] > 0 ? std::pow(rmse / speed, 2) : 1.0;
      }
    }
    std::printf(
        "objective at the start: %.6g plain, %.6g with the column's two halves "
        "(%.6g from compare's metrics)\n",
        plain, with_regions, expected);
    CHECK(with_regions == Approx(expected).epsilon(1e-9));
    CHECK(std::abs(with_regions - plain) > 1e-3 * plain);  // the halves weigh otherwise
    // A region over the air ahead of the flow cannot weigh a simulation: refused, named.
    r = run("calibrate -q --config data/calibrate/calibrate.toml -o twin/air.h5" + one +
            " --region.boxes air=0.15,0.03,0.2,0.05");
    CHECK(r.exit_code == 3);
    CHECK_THAT(r.output, Catch::Contains("holds no usable facet in region 'air'"));
    CHECK_FALSE(fs::exists(twin / "air.h5"));

    // Windows of 3 stages (calibrate.h, "Windows"): each term of the objective compares the
    // mean velocities over its stages, checked here from compare's per-stage fields of the
    // same first run and the measured speeds read from the DIC file: windows [0, 2],
    // [3, 5], [6, 8] and [9], a point counted where both cover it at half of its stages
    // or more (the measured speed: where the DIC has it at half of them or more).
    r = run("calibrate -q --config data/calibrate/calibrate.toml -o twin/windows.h5" + one +
            " --objective.window 3");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    const double windowed = dataset(twin / "windows.h5", "/evaluations/objective")[0];
    CHECK(dataset(twin / "windows.h5", "/evaluations/stage_rmse").size() == 4);
    r = run(
        "compare -q --dic twin/dic.h5 --sph twin/start.h5 -o twin/cmp_plain.h5 "
        "--filter.min_fraction 0.9");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    auto plain_cmp = h5::open_grainflow_file(twin / "cmp_plain.h5", "compare");
    const auto both = h5::read_dataset<std::uint8_t>(plain_cmp.id(), "/fields/both").data;
    const auto dvx = h5::read_dataset<double>(plain_cmp.id(), "/fields/dic_vx").data;
    const auto dvy = h5::read_dataset<double>(plain_cmp.id(), "/fields/dic_vy").data;
    const auto svx = h5::read_dataset<double>(plain_cmp.id(), "/fields/sph_vx").data;
    const auto svy = h5::read_dataset<double>(plain_cmp.id(), "/fields/sph_vy").data;
    REQUIRE(both.size() == stages * n);
    double expected_windows = 0;
    for (std::size_t w0 = 0; w0 < stages; w0 += 3) {
      const std::size_t last = std::min(stages, w0 + 3), size = last - w0;
      double misfit = 0, speed = 0;
      std::size_t compared = 0, measured = 0;
      for (std::size_t i = 0; i < n; ++i) {
        double m[2] = {0, 0}, sim[2] = {0, 0}, d[2] = {0, 0};
        std::size_t c = 0, u = 0;
        for (std::size_t s = w0; s < last; ++s) {
          const std::size_t k = s * n + i;
          const std::uint8_t code = status[k];
          if (code == 0 || code == 5 || code == 7) {
            ++u;
            d[0] += vx.data[k];
            d[1] += vy[k];
          }
          if (!both[k])
            continue;
          ++c;
          m[0] += dvx[k];
          m[1] += dvy[k];
          sim[0] += svx[k];
          sim[1] += svy[k];
        }
        if (u > 0 && 2 * u >= size) {
          speed += (d[0] * d[0] + d[1] * d[1]) / static_cast<double>(u * u);
          ++measured;
        }
        if (c > 0 && 2 * c >= size) {
          misfit += (std::pow(m[0] - sim[0], 2) + std::pow(m[1] - sim[1], 2)) /
                    static_cast<double>(c * c);
          ++compared;
        }
      }
      REQUIRE(compared > 0);
      REQUIRE(measured > 0);
      expected_windows += (misfit / static_cast<double>(compared)) /
                          (speed / static_cast<double>(measured));
    }
    std::printf("objective at the start with windows of 3 stages: %.6g (%.6g from compare's fields)\n",
                windowed, expected_windows);
    CHECK(windowed == Approx(expected_windows).epsilon(1e-6));
    CHECK(std::abs(windowed - plain) > 1e-3 * plain);
    // A window longer than the stages chosen: refused, naming the key.
    r = run("calibrate -q --config data/calibrate/calibrate.toml -o twin/long.h5" + one +
            " --objective.window 11");
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("objective.window"));
    CHECK_FALSE(fs::exists(twin / "long.h5"));
  }

  // The same film with 3 % image noise: the DIC's σ grows with it, and so must the
  // measurement's part of the parameters' uncertainty. A short calibration from the 1 %
  // optimum (first step and tolerance 0.05 of the bounds, no polish, no profile: 11 runs)
  // keeps the Jacobian where the 1 % one was taken; the part is expected about three
  // times as large (4.3 and 4.6 times from the full calibrations, docs/validation.md).
  {
    r =
        run("render -q twin/truth.h5 --camera.width 420 --camera.height 100 --scale 0.5 "
            "--camera.origin 10,90 --fps 100 --time.start 0.04 -n 11 -o 'twin/noisy_%02d.png' "
            "--camera.noise 0.03 --truth twin/noisy_truth.h5");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    r =
        run("correlate -q --images 'twin/noisy_%02d.png' --facet 24 --step 12 --scale 0.5 "
            "--camera.origin 10,90 --fps 100 --camera.y_axis up --camera.start_time 0.04 "
            "-o twin/dic_noisy.h5");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    char toml[1024];
    std::snprintf(toml, sizeof toml,
                  "[scenario]\nfile = \"data/calibrate/column.toml\"\n"
                  "[measurement]\nfile = \"twin/dic_noisy.h5\"\n"
                  "[[parameters]]\nkey = \"material.friction_angle\"\nlower = 20.0\n"
                  "upper = 40.0\nstart = %.17g\n"
                  "[[parameters]]\nkey = \"walls.friction\"\nlower = 0.1\nupper = 0.8\n"
                  "start = %.17g\n"
                  "[optimiser]\ntolerance = 0.05\ninitial_step = 0.05\npolish_steps = 0\n"
                  "[uncertainty]\nprofile_points = 0\n[filter]\nmin_fraction = 0.9\n",
                  best[0], best[1]);
    {
      std::FILE* f = std::fopen((twin / "noisy.toml").c_str(), "w");
      REQUIRE(f);
      std::fputs(toml, f);
      std::fclose(f);
    }
    r = run("calibrate -q --config twin/noisy.toml -o twin/noisy.h5");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    const auto noisy = dataset(twin / "noisy.h5", "/result/sigma_measurement");
    REQUIRE(noisy.size() == 2);
    std::printf(
        "measurement part of the uncertainty, 1 %% -> 3 %% image noise: friction angle %.4g -> "
        "%.4g deg, wall friction %.4g -> %.4g\n",
        sigma_noise[0], noisy[0], sigma_noise[1], noisy[1]);
    for (std::size_t k = 0; k < 2; ++k) {
      CHECK(noisy[k] > 1.5 * sigma_noise[k]);
      CHECK(noisy[k] < 8 * sigma_noise[k]);
    }
  }

  // Stopped by its budget, then resumed with the full one: bit for bit the uninterrupted
  // calibration, also with the resumed part's stencil and profile run two at a time.
  {
    r =
        run("calibrate --config data/calibrate/calibrate.toml -o twin/part.h5 "
            "--optimiser.max_evaluations 8");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    CHECK_THAT(r.output, Catch::Contains("not converged after 8 evaluations"));
    r =
        run("calibrate --config data/calibrate/calibrate.toml -o twin/part.h5 --resume "
            "--uncertainty.parallel_runs 2");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    CHECK_THAT(r.output, Catch::Contains("8 replayed"));
    for (const char* name :
         {"/result/best", "/result/sigma", "/result/sigma_residual", "/result/sigma_measurement",
          "/result/correlation", "/result/stage_rmse", "/result/profile_objective",
          "/evaluations/parameters", "/evaluations/objective"}) {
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
