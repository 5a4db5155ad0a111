// Continuity dρ/dt = −ρ tr L and the density floor: a block in uniform expansion
// v = a (x − x_c), with no gravity, no walls and no stress (the material carries no
// tension), moves ballistically, so its exact density is ρ₀ / (1 + a t)². Inside the
// block (away from the free surface, whose particles miss neighbours) the solver must
// follow it, and stop at the floor f ρ₀ (solver.min_density) — the floor that keeps
// separating grains from dominating their neighbours' velocity gradients.
#include <catch2/catch.hpp>
#include <cmath>

#include "scenes.h"

using namespace grainflow::sph;

namespace {

constexpr double kDx = 0.002, kSide = 0.1, kRate = 5.0;  // [m], [m], a [1/s]

struct Expansion {
  double exact_at_check = 0.0, worst_error_at_check = 0.0;  // interior, relative
  double interior_min = 1e300, overall_min = 1e300, rho0 = 0.0;
  bool finite = true;
};

// Runs to (1 + a t)² = 1.15 (checking the interior against the exact density there),
// then on to (1 + a t)² = 1.5.
Expansion expand(double floor_ratio) {
  const Material m = test::sand(30.0, 0.01);
  SolverSetup setup;
  setup.params.spacing = kDx;
  setup.params.gravity_y = 0.0;
  setup.params.min_density_ratio = floor_ratio;
  setup.materials = {m};
  setup.domain = {-1.0, 1.0, -1.0, 1.0};
  Particles p = test::lattice_block(0.0, 0.0, kSide, kSide, kDx, m);
  const double c = 0.5 * kSide;
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.vx[i] = kRate * (p.x[i] - c);
    p.vy[i] = kRate * (p.y[i] - c);
  }
  Solver solver(setup, std::move(p));
  Expansion out;
  out.rho0 = m.density;
  const double t_check = (std::sqrt(1.15) - 1.0) / kRate, t_end = (std::sqrt(1.5) - 1.0) / kRate;
  bool checked = false;
  while (solver.time() < t_end) {
    solver.step();
    const double t = solver.time();
    if (!checked && t >= t_check) {
      checked = true;
      const double stretch = 1.0 + kRate * t;
      out.exact_at_check = m.density / (stretch * stretch);
      const Particles& q = solver.particles();
      const double margin = 3.0 * solver.kernel().support() * stretch;
      for (std::size_t i = 0; i < q.size(); ++i) {
        if (std::abs(q.x[i] - c) > 0.5 * kSide * stretch - margin ||
            std::abs(q.y[i] - c) > 0.5 * kSide * stretch - margin)
          continue;
        out.worst_error_at_check = std::max(
            out.worst_error_at_check, std::abs(q.density[i] / out.exact_at_check - 1.0));
      }
    }
  }
  const Particles& q = solver.particles();
  const double stretch = 1.0 + kRate * solver.time();
  const double margin = 3.0 * solver.kernel().support() * stretch;
  for (std::size_t i = 0; i < q.size(); ++i) {
    out.overall_min = std::min(out.overall_min, q.density[i]);
    if (std::abs(q.x[i] - c) <= 0.5 * kSide * stretch - margin &&
        std::abs(q.y[i] - c) <= 0.5 * kSide * stretch - margin)
      out.interior_min = std::min(out.interior_min, q.density[i]);
  }
  out.finite = test::all_finite(q);
  return out;
}

}  // namespace

TEST_CASE("density follows a uniform expansion and stops at the floor", "[sph][continuity]") {
  const Expansion e = expand(0.8);
  INFO("interior error at (1 + at)^2 = 1.15: " << e.worst_error_at_check);
  CHECK(e.finite);
  CHECK(e.worst_error_at_check < 0.01);
  // At (1 + at)² = 1.5 the exact density is 0.67 ρ₀: every particle sits at the floor.
  CHECK(e.overall_min >= 0.8 * e.rho0 * (1.0 - 1e-12));
  CHECK(e.interior_min <= 0.8 * e.rho0 * (1.0 + 1e-12));
}

TEST_CASE("without the floor the density falls below it", "[sph][continuity]") {
  const Expansion e = expand(0.0);
  CHECK(e.finite);
  CHECK(e.worst_error_at_check < 0.01);
  CHECK(e.interior_min == Approx(e.rho0 / 1.5).epsilon(0.02));
}
