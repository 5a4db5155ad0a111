// A granular column at rest in a frictionless box, loaded by gravity from zero stress
// and settled with velocity damping, then left undamped: the vertical stress matches
// the weight above, σ_v = ρ g (H − y), within 3 % away from the free surface; the
// horizontal/vertical ratio is near 1 − sin φ; particles do not drift by 1 % of the
// spacing. Coarse (dx = 2.5 mm) with stiffness scaled by 0.01, as all solver tests.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <map>

#include "scenes.h"

using namespace grainflow::sph;

TEST_CASE("hydrostatic column at rest", "[sph][hydrostatic]") {
  const double dx = 0.0025, width = 0.05, height = 0.1, g = 9.81, phi = 35.0;
  const Material m = test::sand(phi, 0.01);
  SolverSetup setup;
  setup.params.spacing = dx;
  setup.params.damping = 60.0;
  setup.materials = {m};
  setup.walls = {test::polyline({{0.0, 0.15}, {0.0, 0.0}, {width, 0.0}, {width, 0.15}}, 0.0)};
  setup.domain = {-0.05, 0.1, -0.05, 0.2};
  Particles p = test::lattice_block(0.0, 0.0, width, height, dx, m);
  const double mass0 = [&] {
    double s = 0.0;
    for (double mi : p.mass)
      s += mi;
    return s;
  }();
  std::map<std::int64_t, double> y0;
  for (std::size_t i = 0; i < p.size(); ++i)
    y0[p.id[i]] = p.y[i];

  Solver settle(setup, std::move(p));
  while (settle.time() < 0.25)
    settle.step();

  SolverSetup still = setup;
  still.params.damping = 0.0;
  Solver solver(still, settle.particles(), settle.time(), settle.step_count());
  std::map<std::int64_t, std::pair<double, double>> start;
  for (std::size_t i = 0; i < solver.particles().size(); ++i)
    start[solver.particles().id[i]] = {solver.particles().x[i], solver.particles().y[i]};
  while (solver.time() < 0.35)
    solver.step();

  const Particles& q = solver.particles();
  REQUIRE(test::all_finite(q));
  CHECK(test::particles_behind_walls(solver) == 0);
  CHECK(solver.total_mass() == Approx(mass0).epsilon(1e-12));

  double drift = 0.0, worst_sv = 0.0, ratio_sum = 0.0;
  int ratio_n = 0;
  for (std::size_t i = 0; i < q.size(); ++i) {
    const auto [xs, ys] = start[q.id[i]];
    drift = std::max(drift, std::hypot(q.x[i] - xs, q.y[i] - ys));
    // The weight above a particle, from where it started (mass is Lagrangian).
    const double depth = height - y0[q.id[i]];
    if (depth < 4.0 * dx)
      continue;  // the free surface's kernel is truncated
    const double expected = -m.density * g * depth;
    worst_sv = std::max(worst_sv, std::abs(q.syy[i] - expected) / std::abs(expected));
    ratio_sum += q.sxx[i] / q.syy[i];
    ++ratio_n;
  }
  const double ratio = ratio_sum / ratio_n;
  const double jaky = 1.0 - std::sin(phi * 3.14159265358979 / 180.0);
  const double nu = m.elastic.poisson_ratio();
  INFO("max |σ_v error| " << worst_sv << ", σ_h/σ_v " << ratio << " (1 − sin φ = " << jaky
                          << ", ν/(1 − ν) = " << nu / (1 - nu) << "), drift " << drift / dx
                          << " dx");
  CHECK(worst_sv < 0.03);
  CHECK(std::abs(ratio - jaky) < 0.05);
  CHECK(drift < 0.01 * dx);
}
