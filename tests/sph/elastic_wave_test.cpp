// A 1-D compression pulse in a laterally confined strip travels at the P-wave speed
// sqrt((K + 4G/3)/ρ) (within 3 %).
#include <catch2/catch.hpp>
#include <cmath>

#include "scenes.h"

using namespace grainflow::sph;

namespace {

// Position of the velocity peak along the centre line (parabolic fit around the maximum).
double peak_position(const Particles& p, double y_centre, double dx) {
  double best = -1.0, best_x = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (std::abs(p.y[i] - y_centre) < 0.5 * dx && p.vx[i] > best) {
      best = p.vx[i];
      best_x = p.x[i];
    }
  double left = 0.0, right = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (std::abs(p.y[i] - y_centre) >= 0.5 * dx)
      continue;
    if (std::abs(p.x[i] - (best_x - dx)) < 0.25 * dx)
      left = p.vx[i];
    if (std::abs(p.x[i] - (best_x + dx)) < 0.25 * dx)
      right = p.vx[i];
  }
  const double denom = left - 2.0 * best + right;
  return denom != 0.0 ? best_x + 0.5 * dx * (left - right) / denom : best_x;
}

}  // namespace

TEST_CASE("elastic compression pulse travels at sqrt((K + 4G/3)/rho)", "[sph][wave]") {
  const double dx = 1e-3, length = 0.3, height = 0.012;
  Material m;
  m.density = 1540.0;
  m.elastic = {15e6, 7e6};
  m.model = DruckerPrager{30.0, 0.0, 1e9, {}};  // cohesion large enough to stay elastic
  const double c = sound_speed(m);

  SolverSetup setup;
  setup.params.spacing = dx;
  setup.params.gravity_y = 0.0;
  setup.params.artificial_stress = 0.0;
  setup.params.cfl = 0.2;
  setup.materials = {m};
  // Frictionless walls above and below keep the strip in uniaxial strain.
  setup.walls = {test::polyline({{0.0, 0.0}, {length, 0.0}}, 0.0),
                 test::polyline({{length, height}, {0.0, height}}, 0.0)};
  setup.domain = {-0.05, length + 0.05, -0.05, height + 0.05};

  Particles p = test::lattice_block(0.0, 0.0, length, height, dx, m);
  // A right-going pulse: v = v0 exp(−((x − x0)/w)²) with σ_xx = −ρ c v (the simple-wave
  // relation), so no left-going pulse is launched.
  const double v0 = 0.01, x0 = 0.06, w = 0.015;
  const double modulus = m.elastic.p_wave_modulus(),
               lateral = m.elastic.bulk_modulus - 2.0 * m.elastic.shear_modulus / 3.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double v = v0 * std::exp(-std::pow((p.x[i] - x0) / w, 2));
    p.vx[i] = v;
    const double strain = -v / c;  // ε_xx of the simple wave
    p.sxx[i] = modulus * strain;
    p.syy[i] = lateral * strain;
    p.szz[i] = lateral * strain;
    p.density[i] = m.density * (1.0 - strain);
  }
  Solver solver(setup, std::move(p));
  // The particle row nearest to the middle of the strip.
  const double row = (std::floor(0.5 * height / dx) + 0.5) * dx;
  // The pulse runs from x = 0.06 m; measure between about 0.11 m and 0.26 m.
  while (solver.time() < 0.05 / c)
    solver.step();
  const double t1 = solver.time(), x1 = peak_position(solver.particles(), row, dx);
  while (solver.time() < 0.2 / c)
    solver.step();
  const double t2 = solver.time(), x2 = peak_position(solver.particles(), row, dx);
  const double measured = (x2 - x1) / (t2 - t1);
  INFO("c = " << c << " m/s, measured " << measured << " m/s");
  CHECK(measured == Approx(c).epsilon(0.03));
  CHECK(solver.wall_corrections() == 0);
}
