// A Lagrangian (tracking) result as the comparison reads it: its velocities compared with a
// simulation at the tracked facets' mid-positions, at the middle of each stage interval.
// First the filter at moving facets on an exact field; then the closed loop: a rigidly
// translating and a rigidly rotating block of particles rendered as speckle images,
// tracked by `grainflow correlate --mode lagrangian`, and compared with the particles'
// own motion. A rigid motion is linear in space, so the simulated side is exact and what
// compare reports must be the tracker's own error, measured here against the exact
// motion; docs/validation.md quotes the numbers.

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "../tools/run_program.h"
#include "grainflow/common/h5.h"
#include "grainflow/compare/comparison.h"
#include "grainflow/compare/measurement.h"
#include "grainflow/compare/measurement_filter.h"
#include "grainflow/compare/render.h"
#include "grainflow/dic/result_reader.h"

using namespace grainflow::compare;
namespace dic = grainflow::dic;
namespace fs = std::filesystem;

namespace {

constexpr double kScale = 1e-4, kFps = 1000, kDx = 2e-4, kH = 1.3 * kDx;  // m/px, 1/s, m, m
constexpr int kSize = 160;                                                // px
constexpr double kCentre = 0.5 * kSize * kScale;                          // m

// A rigid motion of the plane: a translation (ux, uy) [m/s] plus a rotation omega [rad/s]
// about (kCentre, kCentre), exact at any time.
struct RigidMotion {
  double ux = 0, uy = 0, omega = 0;
  std::array<double, 2> position(double x, double y, double t) const {
    const double c = std::cos(omega * t), s = std::sin(omega * t);
    const double dx = x - kCentre, dy = y - kCentre;
    return {kCentre + c * dx - s * dy + ux * t, kCentre + s * dx + c * dy + uy * t};
  }
  std::array<double, 2> velocity(double x, double y, double t) const {
    // At the current position (x, y), the centre having moved with the translation.
    const double dx = x - kCentre - ux * t, dy = y - kCentre - uy * t;
    return {ux - omega * dy, uy + omega * dx};
  }
};

// A square of particles larger than the image, so that the camera sees only material.
ParticleSnapshot block(const RigidMotion& motion, double t) {
  ParticleSnapshot s;
  s.time = t;
  std::int64_t id = 0;
  for (double y0 = -0.006; y0 < 0.022; y0 += kDx) {
    for (double x0 = -0.006; x0 < 0.022; x0 += kDx) {
      const auto p = motion.position(x0, y0, t);
      const auto v = motion.velocity(p[0], p[1], t);
      s.id.push_back(id++);
      s.x.push_back(p[0]);
      s.y.push_back(p[1]);
      s.vx.push_back(v[0]);
      s.vy.push_back(v[1]);
      s.volume.push_back(kDx * kDx);
    }
  }
  return s;
}

Alignment camera_alignment() {
  Alignment a;
  set_scale(a, kScale);
  a.origin_y = kSize;  // y up, the image's bottom row at y = 0
  return a;
}

// Renders the motion as `frames` PNG images f_NN.png in `dir`.
void render_frames(const RigidMotion& motion, int frames, const fs::path& dir) {
  const Alignment align = camera_alignment();
  dic::SpeckleParams speckle;
  speckle.seed = 11;
  const MaterialSpeckles speckles(block(motion, 0), speckle, align, kH);
  dic::CameraParams camera;
  camera.width = camera.height = kSize;
  camera.noise_sigma = 0.01;
  for (int n = 0; n < frames; ++n) {
    const cv::Mat image =
        dic::apply_camera(dic::render_spots(speckles.spots_at(block(motion, n / kFps)),
                                            speckles.background(), kSize, kSize),
                          n, camera);
    char name[32];
    std::snprintf(name, sizeof name, "f_%02d.png", n);
    REQUIRE(cv::imwrite((dir / name).string(), image));
  }
}

SimulationSeries simulation_of(const RigidMotion& motion, int frames) {
  SimulationSeries sim;
  sim.name = "rigid motion";
  for (int n = 0; n < frames; ++n)
    sim.times.push_back(n / kFps);
  sim.load = [motion](std::size_t k) { return block(motion, static_cast<double>(k) / kFps); };
  sim.smoothing_length = kH;
  return sim;
}

struct TrackingError {
  double rmse = 0;          // of the tracked velocity against the exact one [m/s]
  double rmse_current = 0;  // the same with the exact velocity at the current position
  // RMS of the exact velocity at the mid-position and mid-time minus that at the current
  // position and time: what sampling at the current positions adds [m/s].
  double sampling = 0;
  double speed = 0;  // RMS exact speed [m/s]
  std::size_t count = 0;
};

// The tracked velocities of stages 1.. against the exact motion, straight from the file:
// at the mid-position and mid-time (what compare samples) and at the stage's own position
// and time (what it would sample at the current positions).
TrackingError tracking_error(const fs::path& file, const RigidMotion& motion) {
  const dic::DicResultReader r(file);
  TrackingError e;
  double sum = 0, sum_current = 0, sum_sampling = 0, sum_speed = 0;
  const double to_m = kScale;
  for (std::size_t k = 1; k < r.pairs(); ++k) {
    const auto vx = r.field("vx", k), vy = r.field("vy", k);
    const auto x0 = r.field_as_stored("x", k - 1), y0 = r.field_as_stored("y", k - 1);
    const auto x1 = r.field_as_stored("x", k), y1 = r.field_as_stored("y", k);
    const auto status = r.status(k);
    const double t0 = r.time()[k - 1], t1 = r.time()[k];
    for (std::size_t i = 0; i < r.size(); ++i) {
      if (status[i] != dic::FacetStatus::valid || !std::isfinite(vx[i]))
        continue;
      // The image's pixels to the simulation's metres (y up).
      const double mx = 0.5 * (x0[i] + x1[i]) * to_m, my = (kSize - 0.5 * (y0[i] + y1[i])) * to_m;
      const auto v = motion.velocity(mx, my, 0.5 * (t0 + t1));
      const auto w = motion.velocity(x1[i] * to_m, (kSize - y1[i]) * to_m, t1);
      sum += std::pow(vx[i] - v[0], 2) + std::pow(vy[i] - v[1], 2);
      sum_current += std::pow(vx[i] - w[0], 2) + std::pow(vy[i] - w[1], 2);
      sum_sampling += std::pow(v[0] - w[0], 2) + std::pow(v[1] - w[1], 2);
      sum_speed += v[0] * v[0] + v[1] * v[1];
      ++e.count;
    }
  }
  const double components = 2.0 * static_cast<double>(e.count);
  e.rmse = std::sqrt(sum / components);
  e.rmse_current = std::sqrt(sum_current / components);
  e.sampling = std::sqrt(sum_sampling / components);
  e.speed = std::sqrt(sum_speed / static_cast<double>(e.count));
  return e;
}

}  // namespace

TEST_CASE("the filter at moving facets reproduces a rigid rotation exactly", "[lagrangian]") {
  const RigidMotion rotation{0.0, 0.0, 12.5};
  const auto particles_at = block(rotation, 0.004);
  ParticleField particles{particles_at.x, particles_at.y, particles_at.vx, particles_at.vy,
                          particles_at.volume};
  const Alignment align = camera_alignment();
  FacetLayout layout;
  layout.centre_x = {40, 60, 80, 100, 120};
  layout.centre_y = {40, 60, 80, 100, 120};
  // An even width: every second pixel of it must still be centred on the facet.
  layout.facet_width = 20;
  layout.facet_height = 15;
  MovingFacets facets;
  const double c = std::cos(0.05), s = std::sin(0.05);
  for (const double y : layout.centre_y) {
    for (const double x : layout.centre_x) {
      facets.x.push_back(x + 0.37);
      facets.y.push_back(y - 0.81);
      // Windows sheared and rotated: a linear field's window mean is still its centre value.
      facets.fxx.push_back(c);
      facets.fxy.push_back(-s + 0.1);
      facets.fyx.push_back(s);
      facets.fyy.push_back(c);
    }
  }
  facets.x[7] = std::nan("");  // a facet without a position is not sampled
  ResampleParams rp;
  rp.smoothing_length = kH;
  MeasurementFilterParams fp;
  fp.sample_step = 2;
  const SimulatedOnGrid out = simulate_measurement_at(particles, align, layout, facets, rp, fp);
  double largest = 0;
  for (std::size_t i = 0; i < layout.size(); ++i) {
    if (i == 7) {
      CHECK(out.covered[i] == 0);
      CHECK(std::isnan(out.raw_vx[i]));
      continue;
    }
    REQUIRE(out.covered[i] == 1);
    const auto p = pixel_to_sim(align, facets.x[i], facets.y[i]);
    const auto v = sim_vector_to_image(align, rotation.velocity(p[0], p[1], 0.004)[0],
                                       rotation.velocity(p[0], p[1], 0.004)[1]);
    largest = std::max({largest, std::abs(out.vx[i] - v[0]), std::abs(out.vy[i] - v[1]),
                        std::abs(out.raw_vx[i] - v[0]), std::abs(out.raw_vy[i] - v[1])});
  }
  INFO("largest error " << largest << " m/s of speeds up to 0.1 m/s");
  CHECK(largest < 1e-12);
  facets.x.pop_back();
  CHECK_THROWS_WITH(simulate_measurement_at(particles, align, layout, facets, rp, fp),
                    Catch::Contains("do not match the DIC grid"));
}

TEST_CASE("a tracking result compared with rigid motions gives the tracker's own error",
          "[lagrangian]") {
  const fs::path dir = grainflow::test::process_scratch("grainflow_measurement_test");
  constexpr int frames = 7;
  const std::string camera =
      " --fps 1000 --scale 0.1 --camera.origin 0,160 --camera.y_axis up --facet 21 --step 12 ";
  struct Case {
    const char* name;
    RigidMotion motion;
  };
  // 0.45 and 0.3 px per frame; the rotation 1 px per frame at 80 px from its centre.
  for (const Case& c : {Case{"translation", {0.045, -0.03, 0.0}}, Case{"rotation", {0, 0, 12.5}}}) {
    SECTION(c.name) {
      const fs::path case_dir = dir / c.name;
      fs::create_directories(case_dir);
      render_frames(c.motion, frames, case_dir);
      const auto r = grainflow::test::run_grainflow(
          "correlate -q --mode lagrangian --images '" + (case_dir / "f_%02d.png").string() + "'" +
          camera + "-o '" + (case_dir / "track.h5").string() + "'");
      REQUIRE(r.exit_code == 0);

      const MeasurementSeries measured = open_dic_result(case_dir / "track.h5");
      CHECK(measured.moving);
      REQUIRE(measured.times.size() == frames - 1);  // stage 0 has no velocity
      CHECK(measured.times[0] == Approx(0.5e-3).margin(1e-12));
      CHECK(measured.file_stages.back() == frames - 1);

      ComparisonParams params;
      params.alignment = camera_alignment();
      params.resample.smoothing_length = kH;
      const fs::path output = case_dir / "cmp.h5";
      const ComparisonSummary summary =
          run_comparison(measured, simulation_of(c.motion, frames), params, output, "");
      REQUIRE(summary.stages.size() == frames - 1);

      const TrackingError truth = tracking_error(case_dir / "track.h5", c.motion);
      double sum = 0;
      std::size_t count = 0;
      for (const StageMetrics& s : summary.stages) {
        INFO("stage at " << s.time << " s: vx rmse " << s.vx.rmse << ", vy rmse " << s.vy.rmse
                         << " m/s, coverage " << s.vx.coverage << ", within 2 sigma "
                         << s.vx.within_2_sigma << ", " << s.vy.within_2_sigma);
        CHECK(s.vx.coverage > 0.95);
        CHECK(s.sim_time == Approx(s.time).margin(1e-12));
        // 0.01 px per frame is 1e-3 m/s here: 0.0086-0.0138 px per frame measured.
        CHECK(s.vx.rmse < 1.6e-3);
        CHECK(s.vy.rmse < 1.6e-3);
        // The tracker's σ of the chord (measurement.h): 0.92-1 measured, erring high.
        CHECK(s.vx.within_2_sigma > 0.85);
        CHECK(s.vy.within_2_sigma > 0.85);
        sum += s.vx.rmse * s.vx.rmse * static_cast<double>(s.vx.count) +
               s.vy.rmse * s.vy.rmse * static_cast<double>(s.vy.count);
        count += s.vx.count + s.vy.count;
      }
      const double rmse = std::sqrt(sum / static_cast<double>(count));
      INFO(c.name << ": compare's rmse " << rmse << " m/s over " << count / 2
                  << " facet-stages; the tracker against the exact motion " << truth.rmse
                  << " m/s over " << truth.count << ", at the current positions "
                  << truth.rmse_current << " m/s (sampling there adds " << truth.sampling
                  << " m/s)");
      CHECK(count / 2 == truth.count);
      // The simulated side is exact for a rigid motion (a linear field): compare reports
      // the tracker's own error, to the float32 the file stores velocities in.
      CHECK(rmse == Approx(truth.rmse).epsilon(0.02));
      CHECK(rmse < 1.2e-3);
      if (c.motion.omega != 0) {
        // At the current positions the chord's direction is off by half the stage's
        // rotation, 0.0125 rad / 2, of the speed: per component 1/(2 sqrt 2) of it.
        INFO("RMS speed " << truth.speed << " m/s");
        CHECK(truth.sampling == Approx(0.5 * 0.0125 * truth.speed / std::sqrt(2.0)).epsilon(0.02));
        CHECK(truth.rmse_current > truth.rmse);
      } else {
        CHECK(truth.sampling < 1e-12);
      }

      // The file: positions per stage in both axes, the stages the tracking file's.
      auto file = grainflow::h5::open_grainflow_file(output, "compare");
      const auto x = grainflow::h5::read_dataset<double>(file.id(), "/fields/x");
      const auto xm = grainflow::h5::read_dataset<double>(file.id(), "/fields/x_m");
      REQUIRE(x.dims.size() == 3);
      CHECK(x.dims[0] == frames - 1);
      for (std::size_t i = 0; i < x.data.size(); ++i) {
        if (std::isfinite(x.data[i]))
          CHECK(xm.data[i] == Approx(x.data[i] * kScale).margin(1e-12));
      }
      const auto stage = grainflow::h5::read_dataset<std::int64_t>(file.id(), "/stages/dic_pair");
      CHECK(stage.data.front() == 1);
      CHECK(stage.data.back() == frames - 1);
      CHECK(grainflow::h5::exists(file.id(), "/xdmf/000005/xy"));

      // The tracker's own velocity sigma (tracking files of format 3) and the one a file of
      // format 2 gets from its per-reference uncertainties: one rule, the same comparison.
      const fs::path older = case_dir / "track_format2.h5";
      fs::copy_file(case_dir / "track.h5", older, fs::copy_options::overwrite_existing);
      {
        grainflow::h5::File f(older, grainflow::h5::File::Mode::read_write);
        for (const char* name : {"/fields/sigma_vx", "/fields/sigma_vy"})
          REQUIRE(H5Ldelete(f.id(), name, H5P_DEFAULT) >= 0);
        grainflow::h5::write_attribute(f.id(), "grainflow_format_version", std::int64_t{2});
      }
      const MeasurementSeries derived = open_dic_result(older);
      std::size_t with_sigma = 0;
      for (std::size_t k = 0; k < measured.times.size(); ++k) {
        const MeasuredStage a = measured.load(k), b = derived.load(k);
        REQUIRE(a.sigma_vx.size() == a.usable.size());
        REQUIRE(b.sigma_vx.size() == a.usable.size());
        for (std::size_t i = 0; i < a.usable.size(); ++i) {
          if (!a.usable[i]) {
            CHECK(std::isnan(a.sigma_vx[i]));
            CHECK(std::isnan(b.sigma_vx[i]));
            continue;
          }
          // float32 in the file against float32 inputs to the same formula.
          CHECK(a.sigma_vx[i] == Approx(b.sigma_vx[i]).epsilon(1e-6));
          CHECK(a.sigma_vy[i] == Approx(b.sigma_vy[i]).epsilon(1e-6));
          with_sigma += a.sigma_vx[i] > 0 ? 1 : 0;
        }
      }
      CHECK(with_sigma == truth.count);
      const ComparisonSummary again = run_comparison(derived, simulation_of(c.motion, frames),
                                                     params, case_dir / "cmp_format2.h5", "");
      REQUIRE(again.stages.size() == summary.stages.size());
      for (std::size_t k = 0; k < again.stages.size(); ++k) {
        CHECK(again.stages[k].vx.within_2_sigma == summary.stages[k].vx.within_2_sigma);
        CHECK(again.stages[k].vy.within_2_sigma == summary.stages[k].vy.within_2_sigma);
        CHECK(again.stages[k].speed.within_2_sigma == summary.stages[k].speed.within_2_sigma);
      }

      // Profiles and maps need a fixed grid.
      params.profiles.push_back({"line0", 10, 10, 100, 100, 11});
      CHECK_THROWS_WITH(
          run_comparison(measured, simulation_of(c.motion, frames), params, output, ""),
          Catch::Contains("profiles.lines: not available") && Catch::Contains("Lagrangian"));
    }
  }
  fs::remove_all(dir);
}
