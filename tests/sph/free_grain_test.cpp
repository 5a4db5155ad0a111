// A grain with too few neighbours for a stress (solver.h, "Free grains") carries none
// and touches walls as a rigid grain: thrown onto a rough floor it comes to rest within
// 0.2 s of landing (speed below 1 mm/s), and a grain sliding on the floor stops after
// v²/(2 μ g), the Coulomb law. Before, such a grain kept its former overburden stress
// and bounced on the floor at up to 0.27 m/s to the end of a column collapse.
#include <catch2/catch.hpp>
#include <cmath>

#include "scenes.h"

using namespace grainflow::sph;

namespace {

SolverSetup floor_setup(const Material& m, double dx, double mu) {
  SolverSetup setup;
  setup.params.spacing = dx;
  setup.materials = {m};
  setup.walls = {test::polyline({{-0.2, 0.0}, {0.4, 0.0}}, mu)};
  setup.domain = {-0.3, 0.5, -0.05, 0.3};
  return setup;
}

Particles one_grain(const Material& m, double dx, double x, double y, double vx, double vy) {
  Particles p;
  p.add(x, y, m.density * dx * dx, m.density, 0, 0);
  p.vx[0] = vx;
  p.vy[0] = vy;
  // The stress it had in the bulk before it left.
  p.syy[0] = -1.8e3;
  p.sxx[0] = p.szz[0] = -0.8e3;
  return p;
}

double speed(const Solver& s) {
  return std::hypot(s.particles().vx[0], s.particles().vy[0]);
}

}  // namespace

TEST_CASE("an isolated grain thrown onto the floor comes to rest", "[sph][free_grain]") {
  const double dx = 0.0025, mu = 0.6, g = 9.81;
  const Material m = test::sand(30.0, 0.01);
  Solver solver(floor_setup(m, dx, mu), one_grain(m, dx, 0.0, 0.05, 0.3, 0.0));
  REQUIRE_FALSE(solver.in_bulk(0));
  double landed = -1.0;
  while (solver.time() < 0.6) {
    solver.step();
    CHECK(solver.particles().syy[0] == 0.0);
    if (landed < 0.0 && solver.particles().y[0] < 0.5 * dx + 1e-9)
      landed = solver.time();
    if (landed > 0.0 && solver.time() > landed + 0.2)
      break;
  }
  const double free_fall = std::sqrt(2.0 * (0.05 - 0.5 * dx) / g);
  INFO("landed at " << landed << " s (free fall " << free_fall << " s), speed 0.2 s later "
                    << speed(solver) << " m/s, at y = " << solver.particles().y[0]);
  REQUIRE(landed > 0.0);
  CHECK(landed == Approx(free_fall).epsilon(0.02));
  CHECK(speed(solver) < 1e-3);
  CHECK(solver.particles().y[0] == Approx(0.5 * dx).margin(1e-6));
  CHECK(solver.wall_corrections() == 0);
}

TEST_CASE("a grain sliding on the floor stops after v^2 / (2 mu g)", "[sph][free_grain]") {
  const double dx = 0.0025, g = 9.81, v0 = 0.3;
  const Material m = test::sand(30.0, 0.01);
  for (double mu : {0.2, 0.5}) {
    Solver solver(floor_setup(m, dx, mu), one_grain(m, dx, 0.0, 0.5 * dx, v0, 0.0));
    while (solver.time() < 0.5)
      solver.step();
    const double distance = solver.particles().x[0];
    const double expected = v0 * v0 / (2.0 * mu * g);
    INFO("mu " << mu << ": slid " << distance << " m, Coulomb " << expected << " m");
    CHECK(distance == Approx(expected).epsilon(0.03));
    CHECK(speed(solver) < 1e-3);
  }
}
