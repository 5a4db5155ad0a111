// A block on an inclined floor (gravity turned by θ, solver.incline) with wall friction
// μ: where tan θ > μ it slides with a = g (sin θ − μ cos θ), where tan θ < μ it stays
// put. The block (20 × 20 mm, 64 particles) is strong (cohesion 50 kPa, unscaled moduli)
// so that it moves as a rigid body and the test measures the floor's Coulomb friction
// alone; it starts with the stress of its weight's normal part (σ_yy = −ρ g cos θ depth,
// K₀ 0.5). Measured: 2.338 m/s² on 30° with μ = 0.3 against 2.356 (−0.8 %), 1.502 on 20°
// with μ = 0.2 against 1.512 (−0.6 %). Known to fail and not asserted: with μ = 0.5 on
// 35° the block sticks, because the wall's pair forces pull on the tensile rear edge of
// the cohesive block and the front's larger normal forces make up for it, so that the
// particle-wise Coulomb friction exceeds μ times the load (docs/validation.md).
#include <Eigen/Dense>
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "scenes.h"

using namespace grainflow::sph;

namespace {

struct Slide {
  double acceleration = 0.0;  // fitted downhill acceleration of the centre of mass [m/s²]
  double travel = 0.0;        // downhill distance of the centre of mass at the end [m]
};

// Runs the block for `t_end` and fits x̄(t) = x̄₀ + v̄₀ t + a t²/2 to its centre of mass
// after the first 20 ms (the elastic settling onto the floor).
Slide slide(double theta_deg, double mu, double t_end) {
  const double dx = 0.0025, g = 9.81;
  Material m = test::sand(30.0, 1.0);
  m.model = DruckerPrager{30.0, 0.0, 5e4, {}};
  SolverSetup setup;
  setup.params.spacing = dx;
  const double th = theta_deg * std::numbers::pi / 180.0;
  setup.params.gravity_x = g * std::sin(th);
  setup.params.gravity_y = -g * std::cos(th);
  setup.materials = {m};
  setup.walls = {test::polyline({{-0.05, 0.0}, {0.6, 0.0}}, mu)};
  setup.domain = {-0.1, 0.7, -0.05, 0.2};
  Particles p = test::lattice_block(0.0, 0.0, 0.02, 0.02, dx, m);
  // Its weight's normal part as the initial stress, so that it does not bounce.
  test::set_lithostatic(p, 0.02, 0.5, g * std::cos(th));
  Solver solver(setup, std::move(p));
  auto centre = [&] {
    double s = 0.0;
    for (double x : solver.particles().x)
      s += x;
    return s / static_cast<double>(solver.particles().size());
  };
  const double x0 = centre();
  // Least squares of x̄ against (1, t, t²/2).
  double s[3][3] = {}, r[3] = {};
  while (solver.time() < t_end) {
    solver.step();
    const double t = solver.time();
    if (t < 0.02 || solver.step_count() % 10 != 0)
      continue;
    const double b[3] = {1.0, t, 0.5 * t * t}, x = centre();
    for (int i = 0; i < 3; ++i) {
      r[i] += b[i] * x;
      for (int j = 0; j < 3; ++j)
        s[i][j] += b[i] * b[j];
    }
  }
  Eigen::Matrix3d a;
  Eigen::Vector3d rhs;
  for (int i = 0; i < 3; ++i) {
    rhs(i) = r[i];
    for (int j = 0; j < 3; ++j)
      a(i, j) = s[i][j];
  }
  const Eigen::Vector3d c = a.ldlt().solve(rhs);
  REQUIRE(test::all_finite(solver.particles()));
  return {c(2), centre() - x0};
}

}  // namespace

TEST_CASE("a block slides down an incline by Coulomb's law", "[sph][sliding_block]") {
  const double g = 9.81;
  for (auto [theta, mu] : {std::pair{30.0, 0.3}, std::pair{20.0, 0.2}}) {
    const double th = theta * std::numbers::pi / 180.0;
    const double expected = g * (std::sin(th) - mu * std::cos(th));
    const Slide s = slide(theta, mu, 0.15);
    INFO("theta " << theta << " deg, mu " << mu << ": a = " << s.acceleration << " m/s^2, "
                  << "g (sin - mu cos) = " << expected);
    CHECK(s.acceleration == Approx(expected).epsilon(0.02));
  }
}

TEST_CASE("a block stays put where tan theta < mu", "[sph][sliding_block]") {
  const Slide s = slide(15.0, 0.4, 0.15);
  INFO("moved " << s.travel << " m, a = " << s.acceleration);
  // Free sliding would have covered 0.5 g sin θ t² = 29 mm.
  CHECK(std::abs(s.travel) < 2e-4);
}
