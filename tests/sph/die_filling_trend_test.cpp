// Paper A's shoe-speed trend: the faster the shoe, the slower the material falls in it,
// because it has less time to flow freely into the die (paper A measured at most about
// 760 mm/s at 100 mm/s and 180 mm/s at 400 mm/s). The bundled rig (dx = 1 mm, sand,
// stiffness × 0.01, the die in air, the rig's Plexiglas faces with friction 0.4), shoe
// acceleration 10 m/s², at 100, 250 and 400 mm/s: the largest downward speed of the
// material inside the moving shoe, above the plate, while the shoe moves, must fall
// from each speed to the next. "Of the material": the speed at least five particles
// (5 mm² at dx = 1 mm, a DSP facet's area rather than one grain) have at once, taken
// every step (with an earlier form of the gas drag, a single particle dropping off the
// back wall's foot over the die's far edge reached 0.36 m/s at 400 mm/s for a moment,
// where the sagging block's fastest moved at 0.28). The dry plane-strain model (no air, no faces)
// gives 0.50, 0.50 and 0.43 m/s (one particle, 5 ms snapshots): no trend (docs/validation.md). Each
// run also completes with no NaN, no particle inside a wall and its mass conserved.
#include <algorithm>
#include <catch2/catch.hpp>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "grainflow/sph/scenario.h"
#include "scenes.h"

using namespace grainflow;

namespace {

constexpr std::size_t kGroup = 5;  // particles that must reach a speed together

struct Pass {
  double fall_in_shoe = 0.0;  // [m/s]
  double fill_ratio = 0.0;
};

Pass pass_over_die(double speed) {
  const auto file = std::filesystem::path(GRAINFLOW_SOURCE_DIR) / "data/scenarios/die_filling.toml";
  const config::Config c = config::Config::resolve(sph::scenario_schema(), file,
                                                   {{"output.file", "unused.h5", ""},
                                                    {"die.shoe_speed", std::to_string(speed), ""},
                                                    {"die.shoe_acceleration", "10", ""}});
  const sph::Scenario s = sph::build_scenario(c);
  REQUIRE(s.setup.gas.enabled);
  REQUIRE(s.setup.side_faces.friction > 0.0);
  const sph::Wall& shoe = s.setup.walls[1];
  const double stop = sph::pass_duration(shoe.motion.passes[0]);
  const double shoe_width = c.real("die.shoe_width"), shoe_height = c.real("die.shoe_height");
  const double mass0 = static_cast<double>(s.particles.size()) * s.particles.mass[0];
  sph::Solver solver(s.setup, s.particles);
  Pass r;
  std::vector<double> falls;
  while (solver.time() < stop) {
    solver.step();
    if (solver.step_count() % 200 == 0) {
      REQUIRE(sph::test::all_finite(solver.particles()));
      REQUIRE(sph::test::particles_behind_walls(solver) == 0);
    }
    // The shoe's back wall is at x = its displacement; the material side lies between it
    // and the front wall, above the plate and below the lid.
    const double back = sph::wall_displacement(shoe.motion, solver.time()).x();
    const sph::Particles& p = solver.particles();
    falls.clear();
    for (std::size_t i = 0; i < p.size(); ++i)
      if (p.x[i] > back && p.x[i] < back + shoe_width && p.y[i] > 0.0 && p.y[i] < shoe_height)
        falls.push_back(-p.vy[i]);
    if (falls.size() >= kGroup) {
      std::nth_element(falls.begin(), falls.begin() + (kGroup - 1), falls.end(), std::greater<>());
      r.fall_in_shoe = std::max(r.fall_in_shoe, falls[kGroup - 1]);
    }
  }
  r.fill_ratio = sph::test::gauge_fill_ratio(solver.particles(), s.gauge);
  CHECK(solver.total_mass() + solver.discharged_mass() == Approx(mass0).epsilon(1e-12));
  return r;
}

}  // namespace

TEST_CASE("paper A's trend: the fall speed in the shoe falls as the shoe speed rises",
          "[sph][die]") {
  const Pass slow = pass_over_die(0.1), middle = pass_over_die(0.25), fast = pass_over_die(0.4);
  INFO("largest fall speed in the moving shoe "
       << slow.fall_in_shoe << ", " << middle.fall_in_shoe << ", " << fast.fall_in_shoe
       << " m/s at 100, 250, 400 mm/s (paper A: 0.76 at "
          "100, 0.18 at 400); fill ratio at the stop "
       << slow.fill_ratio << ", " << middle.fill_ratio << ", " << fast.fill_ratio);
  CHECK(slow.fall_in_shoe > 1.1 * middle.fall_in_shoe);
  CHECK(middle.fall_in_shoe > 1.1 * fast.fall_in_shoe);
  CHECK(fast.fall_in_shoe < 0.7 * slow.fall_in_shoe);
  for (const Pass& r : {slow, middle, fast}) {
    CHECK(r.fill_ratio > 0.3);
    CHECK(r.fill_ratio <= 1.1);
  }
}
