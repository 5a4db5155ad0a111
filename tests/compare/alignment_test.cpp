#include "grainflow/compare/alignment.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "grainflow/common/error.h"

using namespace grainflow::compare;

TEST_CASE("a known offset, scale and flip map simulation points to pixels", "[alignment]") {
  Alignment a;
  set_scale(a, 1e-4);  // 0.1 mm per px
  a.origin_x = 100;
  a.origin_y = 400;  // the simulation origin (bottom of the die) at row 400
  const auto p = sim_to_pixel(a, 0.005, 0.002);  // 5 mm right, 2 mm up
  CHECK(p[0] == Approx(150));
  CHECK(p[1] == Approx(380));  // up in the simulation is up the image: a smaller row
  const auto v = sim_vector_to_image(a, 0.1, -0.3);  // falling at 0.3 m/s
  CHECK(v[0] == Approx(0.1));
  CHECK(v[1] == Approx(0.3));  // down the image
}

TEST_CASE("pixel <-> simulation mappings round-trip with rotation", "[alignment]") {
  Alignment a;
  set_scale(a, 2.5e-5);
  a.origin_x = -12.5;
  a.origin_y = 300.25;
  a.rotation_deg = 17;
  for (const bool up : {true, false}) {
    a.y_up = up;
    for (const double X : {-0.01, 0.0, 0.0123}) {
      for (const double Y : {-0.002, 0.0071}) {
        const auto p = sim_to_pixel(a, X, Y);
        const auto back = pixel_to_sim(a, p[0], p[1]);
        CHECK(back[0] == Approx(X).margin(1e-15));
        CHECK(back[1] == Approx(Y).margin(1e-15));
        const auto v = sim_vector_to_image(a, X, Y);
        const auto vb = image_vector_to_sim(a, v[0], v[1]);
        CHECK(vb[0] == Approx(X).margin(1e-15));
        CHECK(vb[1] == Approx(Y).margin(1e-15));
      }
    }
  }
  // Rotation by 90 degrees counter-clockwise on screen: +x of the simulation points up.
  a.rotation_deg = 90;
  a.y_up = true;
  const auto v = sim_vector_to_image(a, 1.0, 0.0);
  CHECK(v[0] == Approx(0).margin(1e-12));
  CHECK(v[1] == Approx(-1));
  set_scale(a, 0);
  CHECK_THROWS_AS(validate(a), grainflow::ConfigError);
}

TEST_CASE("control points give back the similarity that made them", "[alignment]") {
  Alignment truth;
  set_scale(truth, 1.7e-4);
  truth.origin_x = 212.5;
  truth.origin_y = 830.25;
  truth.rotation_deg = -3.2;
  const double sims[6][2] = {{0.0, 0.0},  {0.05, 0.0},    {0.05, 0.08},
                             {0.0, 0.08}, {0.021, 0.033}, {0.044, 0.061}};
  // Clicked to ±0.3 px (a fixed pattern, so that the test is exact to repeat).
  const double jitter[6][2] = {{0.3, -0.1},  {-0.2, 0.25}, {0.1, 0.3},
                               {-0.3, -0.2}, {0.2, -0.3},  {0.0, 0.15}};
  for (const bool up : {true, false}) {
    truth.y_up = up;
    std::vector<ControlPoint> points;
    for (int k = 0; k < 6; ++k) {
      const auto p = sim_to_pixel(truth, sims[k][0], sims[k][1]);
      points.push_back({p[0] + jitter[k][0], p[1] + jitter[k][1], sims[k][0], sims[k][1]});
    }
    // The y direction found by the fit, and given.
    for (const std::optional<bool> given : {std::optional<bool>{}, std::optional<bool>{up}}) {
      const Registration r = register_control_points(points, given);
      INFO("y up " << up << ": scale " << r.alignment.scale_x << ", rotation "
                   << r.alignment.rotation_deg << ", rms " << r.rms_residual);
      CHECK(r.alignment.y_up == up);
      CHECK(r.alignment.scale_x == Approx(truth.scale_x).epsilon(2e-3));
      CHECK(r.alignment.scale_y == r.alignment.scale_x);
      CHECK(r.alignment.rotation_deg == Approx(truth.rotation_deg).margin(0.05));
      CHECK(r.alignment.origin_x == Approx(truth.origin_x).margin(0.5));
      CHECK(r.alignment.origin_y == Approx(truth.origin_y).margin(0.5));
      CHECK(r.rms_residual > 0.1);  // the jitter is seen, not fitted away
      CHECK(r.rms_residual < 0.4);
      CHECK(r.max_residual >= r.rms_residual);
    }
    // The wrong y direction cannot fit a non-degenerate set: a residual of many pixels.
    const Registration wrong = register_control_points(points, !up);
    CHECK(wrong.rms_residual > 50);
  }
  std::vector<ControlPoint> two{{0, 0, 0, 0}, {10, 0, 0.001, 0}};
  CHECK_THROWS_AS(register_control_points(two, true), grainflow::InputError);
  std::vector<ControlPoint> same{{0, 0, 0.01, 0.01}, {10, 0, 0.01, 0.01}, {5, 5, 0.01, 0.01}};
  CHECK_THROWS_AS(register_control_points(same, std::nullopt), grainflow::InputError);
}

namespace {
// The similarity as it was written before the mapping became affine: the rotation on
// screen of the flipped, scaled point. The general code must give these bits.
std::array<double, 2> similarity_reference(double rotation_deg, bool y_up, double x, double y) {
  const double a = rotation_deg * std::numbers::pi / 180.0;
  const double c = std::cos(a), s = std::sin(a);
  const double fy = y_up ? -y : y;
  return {c * x + s * fy, -s * x + c * fy};
}
}  // namespace

TEST_CASE("a similarity gives the bits of the rotation and flip", "[alignment]") {
  Alignment a;
  set_scale(a, 2.5e-4);
  a.origin_x = 8.25;
  a.origin_y = 124.5;
  for (const double rotation : {0.0, 3.0, -17.5}) {
    a.rotation_deg = rotation;
    for (const bool up : {true, false}) {
      a.y_up = up;
      for (const double X : {-0.0137, 0.0, 0.02071}) {
        for (const double Y : {-0.0029, 0.0153}) {
          const auto d = similarity_reference(rotation, up, X / 2.5e-4, Y / 2.5e-4);
          const auto p = sim_to_pixel(a, X, Y);
          CHECK(p[0] == 8.25 + d[0]);
          CHECK(p[1] == 124.5 + d[1]);
          const auto v = sim_vector_to_image(a, X, Y);
          const auto w = similarity_reference(rotation, up, X, Y);
          CHECK(v[0] == w[0]);
          CHECK(v[1] == w[1]);
        }
      }
    }
  }
}

TEST_CASE("separate x and y scales and a shear map and round-trip", "[alignment]") {
  Alignment a;
  a.scale_x = 1e-4;
  a.scale_y = 2e-4;  // a pixel twice as tall in the object as wide
  a.origin_x = 100;
  a.origin_y = 400;
  const auto p = sim_to_pixel(a, 0.005, 0.002);
  CHECK(p[0] == Approx(150));  // 5 mm at 0.1 mm/px
  CHECK(p[1] == Approx(390));  // 2 mm up at 0.2 mm/px
  const auto px = sim_vector_to_pixels(a, 0.1, -0.3);
  CHECK(px[0] == Approx(1000));  // px/s
  CHECK(px[1] == Approx(1500));
  a.shear = 0.25;
  a.rotation_deg = 12;
  for (const bool up : {true, false}) {
    a.y_up = up;
    for (const double X : {-0.01, 0.0123}) {
      for (const double Y : {-0.002, 0.0071}) {
        const auto q = sim_to_pixel(a, X, Y);
        const auto back = pixel_to_sim(a, q[0], q[1]);
        CHECK(back[0] == Approx(X).margin(1e-15));
        CHECK(back[1] == Approx(Y).margin(1e-15));
        const auto v = sim_vector_to_image(a, X, Y);
        const auto vb = image_vector_to_sim(a, v[0], v[1]);
        CHECK(vb[0] == Approx(X).margin(1e-15));
        CHECK(vb[1] == Approx(Y).margin(1e-15));
        // Image-axis vectors: A v at the mean pixel size.
        const auto vp = sim_vector_to_pixels(a, X, Y);
        CHECK(v[0] == Approx(vp[0] * std::sqrt(2e-8)).margin(1e-15));
        CHECK(v[1] == Approx(vp[1] * std::sqrt(2e-8)).margin(1e-15));
      }
    }
  }
  a.scale_y = -1e-4;
  CHECK_THROWS_AS(validate(a), grainflow::ConfigError);
  a.scale_y = 2e-4;
  a.shear = std::nan("");
  CHECK_THROWS_AS(validate(a), grainflow::ConfigError);
}

TEST_CASE("control points give back the affine map that made them", "[alignment]") {
  Alignment truth;
  truth.scale_x = 1.7e-4;
  truth.scale_y = 2.1e-4;
  truth.shear = -0.08;
  truth.origin_x = 212.5;
  truth.origin_y = 830.25;
  truth.rotation_deg = 4.5;
  const double sims[6][2] = {{0.0, 0.0},  {0.05, 0.0},    {0.05, 0.08},
                             {0.0, 0.08}, {0.021, 0.033}, {0.044, 0.061}};
  const double jitter[6][2] = {{0.3, -0.1},  {-0.2, 0.25}, {0.1, 0.3},
                               {-0.3, -0.2}, {0.2, -0.3},  {0.0, 0.15}};
  for (const bool up : {true, false}) {
    truth.y_up = up;
    std::vector<ControlPoint> exact, clicked;
    for (int k = 0; k < 6; ++k) {
      const auto p = sim_to_pixel(truth, sims[k][0], sims[k][1]);
      exact.push_back({p[0], p[1], sims[k][0], sims[k][1]});
      clicked.push_back({p[0] + jitter[k][0], p[1] + jitter[k][1], sims[k][0], sims[k][1]});
    }
    // Three exact points fix the map: every parameter back to 1e-9 (relative).
    const std::vector<ControlPoint> three(exact.begin(), exact.begin() + 3);
    for (const std::vector<ControlPoint>* set :
         std::initializer_list<const std::vector<ControlPoint>*>{&three, &exact}) {
      const Registration r = register_control_points(*set, std::nullopt, RegistrationModel::affine);
      INFO("y up " << up << ", " << set->size() << " points: scales " << r.alignment.scale_x << ", "
                   << r.alignment.scale_y << ", shear " << r.alignment.shear << ", rotation "
                   << r.alignment.rotation_deg);
      CHECK(r.alignment.y_up == up);
      CHECK(r.alignment.scale_x == Approx(truth.scale_x).epsilon(1e-9));
      CHECK(r.alignment.scale_y == Approx(truth.scale_y).epsilon(1e-9));
      CHECK(r.alignment.shear == Approx(truth.shear).epsilon(1e-9));
      CHECK(r.alignment.rotation_deg == Approx(truth.rotation_deg).epsilon(1e-9));
      CHECK(r.alignment.origin_x == Approx(truth.origin_x).epsilon(1e-9));
      CHECK(r.alignment.origin_y == Approx(truth.origin_y).epsilon(1e-9));
      CHECK(r.rms_residual < 1e-9);
      CHECK(r.max_residual < 1e-9);
    }
    // Clicked to +-0.3 px: the residual is what is left of the jitter after the six
    // parameters took their share, and the map stays within a fraction of a per cent.
    const Registration r = register_control_points(clicked, up, RegistrationModel::affine);
    INFO("y up " << up << ": rms " << r.rms_residual << " px, largest " << r.max_residual);
    CHECK(r.rms_residual > 0.05);
    CHECK(r.rms_residual < 0.3);
    CHECK(r.max_residual >= r.rms_residual);
    CHECK(r.max_residual < 0.5);
    CHECK(r.alignment.scale_x == Approx(truth.scale_x).epsilon(5e-3));
    CHECK(r.alignment.scale_y == Approx(truth.scale_y).epsilon(5e-3));
    CHECK(r.alignment.shear == Approx(truth.shear).margin(5e-3));
    std::printf(
        "affine fit of 6 points clicked to +-0.3 px, y %s: residual RMS %.3f px, "
        "largest %.3f px; scales %.4f, %.4f mm/px, shear %.4f (true 0.17, 0.21, -0.08)\n",
        up ? "up" : "down", r.rms_residual, r.max_residual, r.alignment.scale_x * 1e3,
        r.alignment.scale_y * 1e3, r.alignment.shear);
    // The similarity cannot take up the aspect and the shear: a residual of pixels.
    CHECK(register_control_points(clicked, up).rms_residual > 3);
    // A y direction that the points contradict.
    CHECK_THROWS_AS(register_control_points(clicked, !up, RegistrationModel::affine),
                    grainflow::InputError);
  }
  // Points on one line fix a similarity but no affine map.
  const std::vector<ControlPoint> line{
      {10, 10, 0.0, 0.0}, {20, 15, 0.01, 0.005}, {40, 25, 0.03, 0.015}, {50, 30, 0.04, 0.02}};
  CHECK_NOTHROW(register_control_points(line, true));
  CHECK_THROWS_WITH(register_control_points(line, true, RegistrationModel::affine),
                    Catch::Contains("lie on one line"));
}

TEST_CASE("a clock offset and rate map stage time to simulation time", "[alignment]") {
  Alignment a;
  a.time_offset = 0.01;
  CHECK(stage_to_sim_time(a, 0.002) == 0.002 + 0.01);
  a.time_rate = 0.5;  // the stage clock runs twice as fast as the simulation's
  CHECK(stage_to_sim_time(a, 0.004) == Approx(0.012).epsilon(1e-15));
  for (const double bad : {0.0, -1.0, std::nan(""), HUGE_VAL}) {
    a.time_rate = bad;
    CHECK_THROWS_AS(validate(a), grainflow::ConfigError);
  }
}
