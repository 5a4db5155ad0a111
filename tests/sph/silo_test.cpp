// Discharge of a small flat-bottomed silo through a central slot (granular MOP, Krieg
// model of paper C): the mass flow rate is steady — within 10 % between 25–50 % and
// 50–75 % discharged — independent of the fill height left, as Beverloo's law says;
// mass inside plus discharged is conserved. Coarse (dx = 2 mm, 3,000 particles, 10
// across the slot), stiffness × 0.002, a 100 mm silo filled to 120 mm with a 20 mm
// slot. With 8 particles across the slot (dx 2.5 mm) the outflow was intermittent enough
// that the two windows' rates moved by ±20 % with any change to the solver's round-off.
#include <catch2/catch.hpp>
#include <cmath>

#include "scenes.h"

using namespace grainflow::sph;

namespace {

// Paper C's granular MOP (Krieg, a₂ = 0.5), stiffness × 0.002.
Material mop() {
  Material m;
  m.density = 1000.0;
  m.elastic = {15e6, 7e6};
  m.model = Krieg{0.0, 0.0, 0.5, {}, {}, 0.0};
  return scaled_material(m, 0.002);
}

// A flat-bottomed silo of `width` with walls 0.2 m high and a central slot, μ 0.6;
// particles leave 3h below the slot.
SolverSetup silo(double width, double slot, double dx, const Material& m) {
  SolverSetup setup;
  setup.params.spacing = dx;
  setup.materials = {m};
  const double left = 0.5 * (width - slot), right = left + slot;
  setup.walls = {test::polyline({{0.0, 0.2}, {0.0, 0.0}, {left, 0.0}}, 0.6),
                 test::polyline({{right, 0.0}, {width, 0.0}, {width, 0.2}}, 0.6)};
  setup.outlets = {{-0.05, 0.15, -3.6 * dx}};
  setup.domain = {-0.05, 0.15, -0.1, 0.3};
  return setup;
}

}  // namespace

TEST_CASE("silo discharge rate is steady", "[sph][silo]") {
  const double dx = 0.002, width = 0.1, fill = 0.12, slot = 0.02;
  const Material m = mop();
  const SolverSetup setup = silo(width, slot, dx, m);
  Particles p = test::lattice_block(0.0, 0.0, width, fill, dx, m);
  test::set_lithostatic(p, fill, 0.43);
  const double mass0 = static_cast<double>(p.size()) * p.mass[0];

  Solver solver(setup, std::move(p));
  double t25 = -1, t50 = -1, t75 = -1;
  std::size_t behind = 0;
  while (solver.time() < 5.0 && t75 < 0) {
    solver.step();
    const double share = solver.discharged_mass() / mass0;
    if (t25 < 0 && share >= 0.25)
      t25 = solver.time();
    if (t50 < 0 && share >= 0.50)
      t50 = solver.time();
    if (t75 < 0 && share >= 0.75)
      t75 = solver.time();
    if (solver.step_count() % 500 == 0) {
      REQUIRE(test::all_finite(solver.particles()));
      behind += test::particles_behind_walls(solver);
      // Mass inside plus discharged is the initial mass, to round-off.
      REQUIRE(solver.total_mass() + solver.discharged_mass() == Approx(mass0).epsilon(1e-12));
    }
  }
  REQUIRE(t75 > 0);
  const double rate1 = 0.25 * mass0 / (t50 - t25), rate2 = 0.25 * mass0 / (t75 - t50);
  INFO("discharge rate " << rate1 << " kg/(m s) for 25-50 %, " << rate2
                         << " for 50-75 %; 75 % at t = " << t75 << " s");
  CHECK(std::abs(rate1 - rate2) / (0.5 * (rate1 + rate2)) < 0.10);
  CHECK(behind == 0);
  // Beverloo in 2-D, W = C rho sqrt(g) (D - k d)^1.5 with C of order 1: a sanity band.
  const double beverloo = m.density * std::sqrt(9.81) * std::pow(slot, 1.5);
  CHECK(rate1 > 0.2 * beverloo);
  CHECK(rate1 < 3.0 * beverloo);
}

// A gate (Wall::removed_at) holds the fill until it opens, then the silo discharges; the
// load on the floors and the gate before the opening is the fill's weight less what the
// side walls' friction carries (Janssen: about 0.8 of it for this narrow silo), and the
// gate's own reaction is reported.
TEST_CASE("a gate holds the fill until it opens", "[sph][silo]") {
  const double dx = 0.002, width = 0.06, fill = 0.05, slot = 0.014, open = 0.1;
  const Material m = mop();
  SolverSetup setup = silo(width, slot, dx, m);
  const double left = 0.5 * (width - slot), right = left + slot;
  setup.walls.push_back(test::polyline({{left, 0.0}, {right, 0.0}}, 0.6));
  setup.walls[2].removed_at = open;
  Particles p = test::lattice_block(0.0, 0.0, width, fill, dx, m);
  test::set_lithostatic(p, fill, default_k0(m));
  Solver solver(setup, std::move(p));
  Solver::WallLoads closed;
  while (solver.time() < open) {
    solver.step();
    if (solver.time() < open)
      closed = solver.wall_loads();  // the last state with the gate there
  }
  const double base_closed = closed.base;
  const double weight = m.density * 9.81 * width * fill;
  CHECK(solver.discharged_mass() == 0.0);
  while (solver.time() < open + 0.2)
    solver.step();
  INFO("floor load with the gate closed " << base_closed << " N/m (weight " << weight
                                          << "), gate's share " << -closed.force[2].y()
                                          << "; discharged 0.2 s after opening "
                                          << solver.discharged_mass() << " kg/m");
  // Everything rests on the floors and the gate but what the walls' friction holds.
  CHECK(base_closed < weight * 1.03);
  CHECK(base_closed > 0.6 * weight);
  CHECK(-closed.force[2].y() > 0.0);
  CHECK(solver.discharged_mass() > 0.05 * m.density * width * fill);
}
