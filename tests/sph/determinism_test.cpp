// The solver's results are bitwise identical for any number of OpenMP threads (gather
// loops in a fixed neighbour order), including through re-sorting and wall contact.
#include <omp.h>

#include <catch2/catch.hpp>

#include "scenes.h"

using namespace grainflow::sph;

namespace {

Particles run(int threads, double skin = 0.5, int resort_every = 7) {
  omp_set_num_threads(threads);
  const double dx = 0.004;
  const Material m = test::sand(30.0, 0.01);
  SolverSetup setup;
  setup.params.spacing = dx;
  setup.params.resort_every = resort_every;
  setup.params.neighbour_skin = skin;
  setup.materials = {m};
  setup.walls = {test::polyline({{0.0, 0.2}, {0.0, 0.0}, {0.4, 0.0}}, 0.6)};
  setup.domain = {-0.1, 0.5, -0.1, 0.3};
  Particles p = test::lattice_block(0.0, 0.0, 0.06, 0.12, dx, m);
  test::set_lithostatic(p, 0.12, 0.4);
  Solver solver(setup, std::move(p));
  for (int k = 0; k < 300; ++k)
    solver.step();
  return solver.particles();
}

}  // namespace

TEST_CASE("results do not depend on the thread count", "[sph][determinism]") {
  const Particles a = run(1), b = run(2), c = run(3);
  REQUIRE(a.size() == b.size());
  REQUIRE(a.size() == c.size());
  bool moved = false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    REQUIRE(a.id[i] == b.id[i]);
    REQUIRE(a.x[i] == b.x[i]);
    REQUIRE(a.y[i] == b.y[i]);
    REQUIRE(a.vx[i] == b.vx[i]);
    REQUIRE(a.sxx[i] == b.sxx[i]);
    REQUIRE(a.density[i] == b.density[i]);
    REQUIRE(a.x[i] == c.x[i]);
    REQUIRE(a.sxy[i] == c.sxy[i]);
    if (a.vx[i] > 1e-3)
      moved = true;
  }
  CHECK(moved);  // the column is collapsing, not sitting still
}

// The Verlet candidate lists are sorted by index, so the sums do not depend on the skin
// or on when the lists were rebuilt (which is what lets a restart match bit for bit).
TEST_CASE("results do not depend on the neighbour skin", "[sph][determinism]") {
  const Particles a = run(2, 0.0, 1000), b = run(2, 0.5, 1000), c = run(2, 2.0, 1000);
  REQUIRE(a.size() == b.size());
  REQUIRE(a.size() == c.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    REQUIRE(a.x[i] == b.x[i]);
    REQUIRE(a.vy[i] == b.vy[i]);
    REQUIRE(a.syy[i] == b.syy[i]);
    REQUIRE(a.x[i] == c.x[i]);
    REQUIRE(a.density[i] == c.density[i]);
  }
}
