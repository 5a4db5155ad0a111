// Geostatic columns at φ = 25°, 30°, 35° and 40° start inside the yield cone and stay
// at rest: a column in a frictionless box, started from σ_v = −ρ g (H − y) with the
// default K₀ (Jaky's 1 − sin φ, moved into the cone where it lies outside, material.h)
// and left undamped: the load on the floor and the stress of the bottom rows within 3 %
// of ρ g H, no plastic strain below the top two rows. (The top row, at depth Δx/2 where
// the kernel is truncated by the free surface and the stress is 20 Pa, and its corners
// at the walls yield a little as the column settles: equivalent plastic strain up to
// 1e-4 at 25-40°.) The elastic ν/(1 − ν) = 0.425 of the moduli,
// the default before, lies outside the cone at 25° and 30°, so that a column started
// with it yields at once (checked below, so the test fails if the old default returned).
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "scenes.h"

using namespace grainflow::sph;

namespace {

Stress geostatic(double k0, double sv) {
  return {k0 * sv, sv, 0.0, k0 * sv};
}

}  // namespace

TEST_CASE("K0 range of the yield cone", "[sph][geostatic]") {
  for (double phi : {25.0, 30.0, 35.0, 40.0}) {
    const Material m = test::sand(phi, 0.01);
    const K0Range r = admissible_k0(m);
    INFO("phi " << phi << ": K0 from " << r.min << " to " << r.max);
    // On the bounds the state is on the cone; just outside them it is refused.
    CHECK(admits(m, geostatic(r.min * (1 + 1e-9), -1e3)));
    CHECK_FALSE(admits(m, geostatic(r.min * (1 - 1e-6), -1e3)));
    CHECK(admits(m, geostatic(r.max * (1 - 1e-9), -1e3)));
    CHECK_FALSE(admits(m, geostatic(r.max * (1 + 1e-6), -1e3)));
    const double k0 = default_k0(m);
    CHECK(admits(m, geostatic(k0, -1e3)));
    const double jaky = 1.0 - std::sin(phi * std::numbers::pi / 180.0);
    if (admits(m, geostatic(jaky, -1e3)) && jaky > r.min / 0.9)
      CHECK(k0 == Approx(jaky));
  }
  // The Krieg cone of paper C's granular MOP (a₂ = 0.5, φ 30.6° in triaxial compression).
  Material mop;
  mop.model = Krieg{0.0, 0.0, 0.5, {}, {}, 0.0};
  CHECK(friction_angle_deg(mop) == Approx(30.6).margin(0.05));
  CHECK(admits(mop, geostatic(default_k0(mop), -1e3)));
  CHECK_FALSE(admits(mop, geostatic(admissible_k0(mop).min * 0.99, -1e3)));
  // The old default at 25° and 30° is outside.
  for (double phi : {25.0, 30.0}) {
    const Material m = test::sand(phi, 0.01);
    const double nu = m.elastic.poisson_ratio();
    CHECK_FALSE(admits(m, geostatic(nu / (1.0 - nu), -1e3)));
  }
}

TEST_CASE("geostatic columns stay elastic and carry their weight", "[sph][geostatic]") {
  const double dx = 0.0025, width = 0.05, height = 0.1, g = 9.81;
  for (double phi : {25.0, 30.0, 35.0, 40.0}) {
    const Material m = test::sand(phi, 0.01);
    SolverSetup setup;
    setup.params.spacing = dx;
    setup.materials = {m};
    setup.walls = {test::polyline({{0.0, 0.15}, {0.0, 0.0}, {width, 0.0}, {width, 0.15}}, 0.0)};
    setup.domain = {-0.05, 0.1, -0.05, 0.2};
    Particles p = test::lattice_block(0.0, 0.0, width, height, dx, m);
    const double k0 = default_k0(m);
    test::set_lithostatic(p, height, k0);
    Solver solver(setup, std::move(p));
    // Five times the time a P wave needs to cross the column and back.
    const double t_end = 10.0 * height / sound_speed(m);
    double worst_base = 0.0;
    while (solver.time() < t_end) {
      solver.step();
      if (solver.step_count() % 50 == 0) {
        const double base = solver.wall_loads().base;
        worst_base = std::max(worst_base, std::abs(base / (m.density * g * height * width) - 1));
      }
    }
    const Particles& q = solver.particles();
    REQUIRE(test::all_finite(q));
    double plastic = 0.0, surface_plastic = 0.0, bottom = 0.0;
    int bottom_n = 0;
    for (std::size_t i = 0; i < q.size(); ++i) {
      if (q.y[i] < height - 2.0 * dx)
        plastic = std::max(plastic, q.plastic_strain[i]);
      else
        surface_plastic = std::max(surface_plastic, q.plastic_strain[i]);
      if (q.y[i] < dx) {
        bottom += q.syy[i] / (-m.density * g * (height - q.y[i]));
        ++bottom_n;
      }
    }
    bottom /= bottom_n;
    INFO("phi " << phi << ": K0 " << k0 << ", floor load off by at most " << worst_base
                << ", bottom row sigma_yy / rho g (H - y) " << bottom << ", plastic strain "
                << plastic << " (top two rows " << surface_plastic << ")");
    CHECK(worst_base < 0.03);
    CHECK(std::abs(bottom - 1.0) < 0.03);
    CHECK(plastic == 0.0);
    CHECK(surface_plastic < 3e-4);
  }
}
