#include "grainflow/compare/resample.h"

#include <catch2/catch.hpp>
#include <cmath>

#include "grainflow/common/error.h"
#include "grainflow/compare/measurement_filter.h"

using namespace grainflow::compare;

namespace {
// A block of material [0, width] x [0, height] on a square lattice of spacing dx carrying
// v = (a + b x + c y, d + e x + f y).
ParticleField linear_block(double width, double height, double dx) {
  ParticleField p;
  for (double y = 0.5 * dx; y < height; y += dx) {
    for (double x = 0.5 * dx; x < width; x += dx) {
      p.x.push_back(x);
      p.y.push_back(y);
      p.vx.push_back(0.2 + 3.0 * x - 1.0 * y);
      p.vy.push_back(-0.5 + 0.5 * x + 2.0 * y);
      p.volume.push_back(dx * dx);
    }
  }
  return p;
}
}  // namespace

TEST_CASE("a linear field carried by particles is returned within 1 % inside", "[resample]") {
  const double dx = 5e-4, h = 1.3 * dx;
  const auto particles = linear_block(0.03, 0.02, dx);
  std::vector<double> qx, qy;
  for (double y = 3 * h; y < 0.02 - 3 * h; y += 0.0013) {
    for (double x = 3 * h; x < 0.03 - 3 * h; x += 0.0017) {
      qx.push_back(x);
      qy.push_back(y);
    }
  }
  ResampleParams params;
  params.smoothing_length = h;
  const auto s = resample(particles, qx, qy, params);
  const double range_x = 3.0 * 0.03 + 1.0 * 0.02, range_y = 0.5 * 0.03 + 2.0 * 0.02;
  double worst = 0;
  for (std::size_t i = 0; i < qx.size(); ++i) {
    REQUIRE(s.covered[i]);
    CHECK(s.support[i] == Approx(1.0).epsilon(0.02));
    worst = std::max(worst, std::abs(s.vx[i] - (0.2 + 3.0 * qx[i] - 1.0 * qy[i])) / range_x);
    worst = std::max(worst, std::abs(s.vy[i] - (-0.5 + 0.5 * qx[i] + 2.0 * qy[i])) / range_y);
  }
  INFO("worst relative error " << worst);
  CHECK(worst < 0.01);
}

TEST_CASE("points without material around them are masked, the surface is half", "[resample]") {
  const double dx = 5e-4, h = 1.3 * dx;
  const auto particles = linear_block(0.01, 0.01, dx);
  ResampleParams params;
  params.smoothing_length = h;
  params.min_support = 0.4;
  const auto s = resample(particles, {0.005, 0.005, 0.02, 0.005 + 0.8 * dx},
                          {0.005, 0.01, 0.005, 0.01 + 3 * h}, params);
  CHECK(s.covered[0] == 1);
  CHECK(s.support[1] == Approx(0.5).margin(0.05));  // on the free surface
  CHECK(s.covered[2] == 0);
  CHECK(std::isnan(s.vx[2]));  // flagged, never 0
  CHECK(s.support[3] == 0);
  params.smoothing_length = 0;
  CHECK_THROWS_AS(resample(particles, {0.0}, {0.0}, params), grainflow::ConfigError);
}

TEST_CASE("the facet-window filter of a uniform field is the identity", "[resample]") {
  ParticleField p;
  const double dx = 4e-4;
  for (double y = 0.5 * dx; y < 0.02; y += dx) {
    for (double x = 0.5 * dx; x < 0.02; x += dx) {
      p.x.push_back(x);
      p.y.push_back(y);
      p.vx.push_back(0.12);
      p.vy.push_back(-0.34);
      p.volume.push_back(dx * dx);
    }
  }
  Alignment a;
  set_scale(a, 1e-4);  // the block is 200 x 200 px
  a.origin_x = 0;
  a.origin_y = 200;
  FacetLayout layout;
  for (double c = 40; c <= 160; c += 16) {
    layout.centre_x.push_back(c);
    layout.centre_y.push_back(c);
  }
  ResampleParams rp;
  rp.smoothing_length = 1.3 * dx;
  MeasurementFilterParams filter;
  filter.integration_k = 3;
  filter.sample_step = 2;
  const auto g = simulate_measurement(p, a, layout, rp, filter);
  for (std::size_t i = 0; i < layout.size(); ++i) {
    REQUIRE(g.covered[i]);
    CHECK(g.vx[i] == Approx(0.12).epsilon(1e-9));
    CHECK(g.vy[i] == Approx(0.34).epsilon(1e-9));  // image y points down
    CHECK(g.raw_vx[i] == Approx(0.12).epsilon(1e-9));
  }
}

TEST_CASE("facets beyond the material are masked by the filter", "[resample]") {
  const double dx = 4e-4;
  const auto p = linear_block(0.01, 0.01, dx);  // 100 x 100 px
  Alignment a;
  set_scale(a, 1e-4);
  a.origin_y = 100;
  FacetLayout layout;
  layout.centre_x = {50, 150};
  layout.centre_y = {50};
  ResampleParams rp;
  rp.smoothing_length = 1.3 * dx;
  const auto g = simulate_measurement(p, a, layout, rp, MeasurementFilterParams{});
  CHECK(g.covered[0] == 1);
  CHECK(g.covered[1] == 0);
  // A linear field's window mean is its value at the window centre.
  CHECK(g.vx[0] == Approx(0.2 + 3.0 * 0.005 - 1.0 * 0.005).epsilon(1e-3));
}

TEST_CASE("a rotating disc's velocity at its rim: moving least squares exact, Shepard not",
          "[resample]") {
  // Rigid rotation about the centre: a linear field, which the Shepard sum returns as its
  // value at the centroid of the neighbours, so that it errs where they lie on one side.
  const double dx = 5e-4, h = 1.2 * dx, radius = 0.01, omega = 20.0;  // ω R = 0.2 m/s
  ParticleField p;
  for (double y = -radius + 0.5 * dx; y < radius; y += dx)
    for (double x = -radius + 0.5 * dx; x < radius; x += dx)
      if (std::hypot(x, y) < radius) {
        p.x.push_back(x);
        p.y.push_back(y);
        p.vx.push_back(-omega * y);
        p.vy.push_back(omega * x);
        p.volume.push_back(dx * dx);
      }
  std::vector<double> qx, qy;
  for (double y = -radius - h; y < radius + h; y += 0.37 * dx)
    for (double x = -radius - h; x < radius + h; x += 0.41 * dx) {
      qx.push_back(x);
      qy.push_back(y);
    }
  ResampleParams params;
  params.smoothing_length = h;
  auto worst = [&](ResampleMethod method, bool rim) {
    params.method = method;
    const auto s = resample(p, qx, qy, params);
    double e = 0;
    std::size_t count = 0;
    for (std::size_t i = 0; i < qx.size(); ++i) {
      const double r = std::hypot(qx[i], qy[i]);
      if (!s.covered[i]) {
        CHECK(std::isnan(s.vx[i]));  // flagged, never 0
        continue;
      }
      if (rim ? r < radius - 2.0 * h : r > radius - 3.0 * h)
        continue;
      ++count;
      e = std::max(e, std::hypot(s.vx[i] + omega * qy[i], s.vy[i] - omega * qx[i]));
    }
    REQUIRE(count > 100);
    return e;
  };
  const double mls_rim = worst(ResampleMethod::mls, true);
  const double mls_inside = worst(ResampleMethod::mls, false);
  const double shepard_rim = worst(ResampleMethod::shepard, true);
  const double shepard_inside = worst(ResampleMethod::shepard, false);
  INFO("largest error [m/s]: MLS rim " << mls_rim << ", inside " << mls_inside << "; Shepard rim "
                                       << shepard_rim << ", inside " << shepard_inside);
  CHECK(mls_rim < 1e-12);
  CHECK(mls_inside < 1e-12);
  CHECK(shepard_rim > 1e-3);  // the bias the moving least squares removes
}
