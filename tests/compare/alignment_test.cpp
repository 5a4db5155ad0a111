#include "grainflow/compare/alignment.h"

#include <catch2/catch.hpp>

#include "grainflow/common/error.h"

using namespace grainflow::compare;

TEST_CASE("a known offset, scale and flip map simulation points to pixels", "[alignment]") {
  Alignment a;
  a.scale = 1e-4;  // 0.1 mm per px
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
  a.scale = 2.5e-5;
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
  a.scale = 0;
  CHECK_THROWS_AS(validate(a), grainflow::ConfigError);
}

TEST_CASE("control points give back the similarity that made them", "[alignment]") {
  Alignment truth;
  truth.scale = 1.7e-4;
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
      INFO("y up " << up << ": scale " << r.alignment.scale << ", rotation "
                   << r.alignment.rotation_deg << ", rms " << r.rms_residual);
      CHECK(r.alignment.y_up == up);
      CHECK(r.alignment.scale == Approx(truth.scale).epsilon(2e-3));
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
