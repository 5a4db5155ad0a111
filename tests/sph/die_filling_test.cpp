// Fill-shoe die filling (paper A geometry: shoe 50 × 55 mm, die 20 × 24 mm) at shoe
// speeds of 100, 250 and 400 mm/s: the run completes with no NaN, no particle inside a
// wall and the mass conserved, and material reaches the die (at least 30 % of its
// capacity by mass). The bundled rig (in air, between faces with friction) but coarse
// (dx = 2 mm, 375 particles, 10 across the die), stiffness × 0.01, shoe acceleration
// 10 m/s².
// Regression: at 100 mm/s a particle lying on the plate inside the shoe used to gain
// density (to 3.4 ρ₀) while its stress stayed at the tension cut-off, and gave way when
// the shoe came to rest (speeds of 200 m/s at t = 0.818 s, then "a particle left the
// domain"). The density now follows the same volumetric strain rate as the stress; the
// test bounds the density and the speed after the stop. Paper A's trend with the shoe
// speed is die_filling_trend_test's, at dx = 1 mm.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "grainflow/sph/scenario.h"
#include "grainflow/sph/solver3d.h"
#include "scenario_files.h"
#include "scenes.h"

using namespace grainflow;

namespace {

struct FillResult {
  double fill_ratio = 0.0, max_fall_speed = 0.0;
  double max_density = 0.0, density0 = 0.0;  // largest density of any particle [kg/m³]
  double max_speed_at_rest = 0.0;            // largest speed once the shoe stopped [m/s]
};

// The bundled die-filling file at dx = 2 mm, with `more` keys on top.
config::Config die_config(std::vector<config::Override> more = {}) {
  const auto file = std::filesystem::path(GRAINFLOW_SOURCE_DIR) / "data/scenarios/die_filling.toml";
  more.push_back({"output.file", "unused.h5", ""});
  more.push_back({"particles.spacing", "0.002", ""});
  return config::Config::resolve(sph::scenario_schema(), file, more);
}

FillResult fill_die(double speed) {
  const config::Config c = die_config(
      {{"die.shoe_speed", std::to_string(speed), ""}, {"die.shoe_acceleration", "10", ""}});
  const sph::Scenario s = sph::build_scenario(c);
  const auto& shoe = s.setup.walls[1].motion;
  const double stop = sph::pass_duration(shoe.passes[0]);
  const double end = stop + 0.1;  // and let it settle
  const double mass0 = static_cast<double>(s.particles.size()) * s.particles.mass[0];
  sph::Solver solver(s.setup, s.particles);
  FillResult r;
  r.density0 = s.particles.density[0];
  while (solver.time() < end) {
    solver.step();
    if (solver.step_count() % 200 == 0) {
      REQUIRE(sph::test::all_finite(solver.particles()));
      REQUIRE(sph::test::particles_behind_walls(solver) == 0);
    }
    const sph::Particles& p = solver.particles();
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (p.x[i] > s.gauge.x_min && p.x[i] < s.gauge.x_max && p.y[i] < 0.0)
        r.max_fall_speed = std::max(r.max_fall_speed, -p.vy[i]);
      r.max_density = std::max(r.max_density, p.density[i]);
      if (solver.time() > stop)
        r.max_speed_at_rest = std::max(r.max_speed_at_rest, std::hypot(p.vx[i], p.vy[i]));
    }
  }
  r.fill_ratio = sph::test::gauge_fill_ratio(solver.particles(), s.gauge);
  // Inside plus spilled past the plate's ends (a grain thrown out of the rig).
  CHECK(solver.total_mass() + solver.discharged_mass() == Approx(mass0).epsilon(1e-12));
  CHECK(sph::test::particles_behind_walls(solver) == 0);
  return r;
}

}  // namespace

TEST_CASE("die filling completes at 250 and 400 mm/s", "[sph][die]") {
  const FillResult slow = fill_die(0.25), fast = fill_die(0.4);
  INFO("fill ratio " << slow.fill_ratio << " at 250 mm/s, " << fast.fill_ratio
                     << " at 400 mm/s; largest fall speed in the die " << slow.max_fall_speed
                     << " and " << fast.max_fall_speed << " m/s");
  for (const FillResult& r : {slow, fast}) {
    CHECK(r.fill_ratio > 0.3);
    CHECK(r.fill_ratio <= 1.1);
    CHECK(r.max_fall_speed > 0.0);
  }
}

// The case that blew up when the shoe came to rest. Without the defect the densest
// particle stays within 25 % of ρ₀ (1.15 ρ₀ measured, 1.10 in the dry model; 3.4 ρ₀
// before the fix) and, once the shoe has stopped, nothing moves faster than 0.11 m/s
// (0.31 m/s in the dry model); free fall from the 30 mm fill height would give 0.77 m/s.
TEST_CASE("die filling at 100 mm/s: the shoe comes to rest without a blow-up", "[sph][die]") {
  const FillResult r = fill_die(0.1);
  INFO("fill ratio " << r.fill_ratio << ", largest density " << r.max_density / r.density0
                     << " rho0, largest speed after the stop " << r.max_speed_at_rest << " m/s");
  CHECK(r.fill_ratio > 0.3);
  CHECK(r.fill_ratio <= 1.1);
  CHECK(r.max_density < 1.25 * r.density0);
  CHECK(r.max_speed_at_rest < 0.77);
}

// A grain thrown out of the shoe past the plate's back end (one flew off at 1.2 m/s
// after being pinched between the shoe's back wall and the die's far edge) has left
// the rig: it is removed and counted as spilled instead of ending the run.
TEST_CASE("die filling: a grain past the plate's end is spilled, not an error", "[sph][die]") {
  const config::Config c = die_config();
  sph::Scenario s = sph::build_scenario(c);
  const double sw = c.real("die.shoe_width");
  const std::size_t n = s.particles.size();
  // The last particle (the fill's top right corner) moved to 10 mm behind the plate's
  // back end and 20 mm above it, away from every wall, flying backwards.
  const std::size_t last = n - 1;
  s.particles.x[last] = -sw - 0.01;
  s.particles.y[last] = 0.02;
  s.particles.vx[last] = -1.0;
  const double mass0 = static_cast<double>(n) * s.particles.mass[0];
  sph::Solver solver(s.setup, s.particles);
  for (int k = 0; k < 10; ++k)
    solver.step();
  CHECK(solver.particles().size() == n - 1);
  CHECK(solver.discharged_mass() == Approx(s.particles.mass[last]).epsilon(1e-12));
  CHECK(solver.total_mass() + solver.discharged_mass() == Approx(mass0).epsilon(1e-12));
}

namespace {

struct DieUnderShoe {
  double fastest = 0.0;    // the largest speed of any die particle [m/s]
  double top_shift = 0.0;  // mean displacement along the shoe's path of the top row [m]
};

// The die filled to its top with material at rest, the shoe empty, and the shoe's pass
// over it.
DieUnderShoe die_under_passing_shoe(bool shoe_acts_beyond_ends) {
  const config::Config c = die_config({{"die.shoe_speed", "0.4", ""},
                                       {"die.shoe_acceleration", "10", ""},
                                       {"material.stiffness_scale", "0.01", ""}});
  sph::Scenario s = sph::build_scenario(c);
  s.setup.walls[1].acts_beyond_ends = shoe_acts_beyond_ends;
  const double dx = c.real("particles.spacing"), depth = c.real("die.die_depth");
  s.particles = sph::test::lattice_block(s.gauge.x_min, -depth, s.gauge.x_max - s.gauge.x_min,
                                         depth, dx, s.setup.materials[0]);
  sph::test::set_lithostatic(s.particles, 0.0, 0.5);
  const double end = sph::pass_duration(s.setup.walls[1].motion.passes[0]);
  sph::Solver solver(s.setup, s.particles);
  DieUnderShoe r;
  while (solver.time() < end) {
    solver.step();
    const sph::Particles& p = solver.particles();
    for (std::size_t i = 0; i < p.size(); ++i)
      r.fastest = std::max(r.fastest, std::hypot(p.vx[i], p.vy[i]));
  }
  const sph::Particles& p = solver.particles();
  REQUIRE(sph::test::all_finite(p));
  REQUIRE(p.size() == s.particles.size());
  // The solver keeps its own order; the ids are the lattice's.
  int top = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto id = static_cast<std::size_t>(p.id[i]);
    if (s.particles.y[id] > -dx) {
      r.top_shift += p.x[i] - s.particles.x[id];
      ++top;
    }
  }
  r.top_shift /= top;
  return r;
}

}  // namespace

// The shoe's walls end on the plate; the die's material lies below their ends but within
// a kernel support of their lowest dummy layers. A full die under a passing empty shoe
// must stay at rest: the walls do not act beyond their ends. When they did, the top layer
// was dragged along with the walls and pinched at the die's far edge (1.1 m/s, the top
// row carried 74 mm on average). The lattice's own settling reaches 0.010 m/s (0.018 m/s
// in the dry model) with the shoe at rest; the passing shoe adds nothing to it (top row
// shifted by 2e-8 m).
TEST_CASE("the passing shoe's walls do not drag the die's material below their ends",
          "[sph][die]") {
  const DieUnderShoe cut = die_under_passing_shoe(false);
  const DieUnderShoe reaching = die_under_passing_shoe(true);
  INFO("largest speed in the die " << cut.fastest << " m/s, top row shifted " << cut.top_shift
                                   << " m; with the walls acting beyond their ends "
                                   << reaching.fastest << " m/s, " << reaching.top_shift << " m");
  CHECK(cut.fastest < 0.02);
  CHECK(std::abs(cut.top_shift) < 1e-4);
  CHECK(reaching.fastest > 0.1);
  CHECK(reaching.top_shift > 2e-4);
}

// The bundled 3-D die filling (data/scenarios/die_filling_3d.toml: the plate with the
// die's pocket and the shoe as STL meshes, the shoe and its faces moving, in air) at
// dx 2.5 mm (1,920 particles, 8 across the die), the shoe at 400 mm/s with 10 m/s²: it
// completes with no particle inside a wall, the mass conserved, the material carried
// along by the shoe and some of it in the die. Measured: fill ratio 0.550 (0.552 dry);
// the no-penetration safeguard put back a particle found behind a wall 280 times
// (docs/sph.md, "The safeguard").
TEST_CASE("3-D die filling with mesh walls and a moving shoe", "[sph][die][3d]") {
  sph::Scenario s = sph::build_scenario(
      sph::test::resolve_scenario("die_filling_3d.toml", {{"particles.spacing", "0.0025", ""}}));
  double stop = 0.0;
  for (sph::Wall3& w : s.setup.walls_3d)
    for (sph::MotionPass& pass : w.motion.passes) {
      pass.speed = 0.4;
      pass.acceleration = 10.0;
      stop = std::max(stop, sph::pass_duration(pass));
    }
  const double mass0 = static_cast<double>(s.particles.size()) * s.particles.mass[0];
  sph::Solver3 solver(s.setup, s.particles);
  while (solver.time() < stop + 0.1) {
    solver.step();
    if (solver.step_count() % 500 == 0)
      REQUIRE(sph::test::all_finite(solver.particles()));
  }
  const sph::Particles& p = solver.particles();
  CHECK(solver.total_mass() + solver.discharged_mass() == Approx(mass0).epsilon(1e-12));
  // Nothing inside a wall where the walls are now.
  std::size_t inside = 0;
  for (const sph::Wall3& w : s.setup.walls_3d) {
    const Eigen::Vector3d d = sph::wall_displacement(w.motion, solver.time());
    for (std::size_t i = 0; i < p.size(); ++i)
      inside += sph::surface_distance(w, Eigen::Vector3d(p.x[i], p.y[i], p.z[i]) - d).distance < 0.0;
  }
  CHECK(inside == 0);
  const double fill = sph::test::gauge_fill_ratio(p, s.gauge);
  // The shoe moved 80 mm: what is left above the plate went with it.
  double above = 0.0, x_above = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.y[i] > 0.0) {
      above += p.mass[i];
      x_above += p.mass[i] * p.x[i];
    }
  INFO("fill ratio " << fill << ", mean x above the plate " << x_above / above << " m, "
                     << solver.wall_corrections() << " wall corrections");
  CHECK(fill > 0.2);
  CHECK(fill <= 1.1);
  CHECK(x_above / above > 0.08);  // it started at 0.025 m
  std::printf("3-D die filling at 400 mm/s, dx 2.5 mm: fill ratio %.3f, %lld wall corrections\n",
              fill, static_cast<long long>(solver.wall_corrections()));
}
