#pragma once
// Scenarios as data: the keys of a `grainflow simulate` configuration (a TOML file in
// data/scenarios/, every key also a command-line option) and the construction of the
// particles, walls, outlets and material they describe. Three built-in rigs and rigs
// described as data (custom: rig.* keys, lists of blocks, walls and outlets):
//   column_collapse  a column of width × height against a back wall on a long floor;
//   die_filling      a fill shoe (open at the bottom) passing over a die cavity in a
//                    base plate, forward and optionally back (thesis paper A §2.2, B §2);
//   silo_discharge   a flat-bottomed silo with a central slot outlet (paper C §2.4).
// Every cross-key problem (material overlapping a wall, a friction angle ≥ 90°, a
// missing material parameter, a time step above the CFL limit) is a ConfigError
// naming the key and where it was set.
//
// Threading: pure functions of an immutable Config.

#include <limits>
#include <string>
#include <vector>

#include "grainflow/common/config.h"
#include "grainflow/sph/solver.h"

namespace grainflow::sph {

config::Schema scenario_schema();

// A region whose contents the time series reports (the die cavity of die filling).
struct Gauge {
  bool active = false;
  double x_min = 0.0, x_max = 0.0, y_min = 0.0, y_max = 0.0;
  // 3-D: the box's z range (2-D: unbounded).
  double z_min = -std::numeric_limits<double>::infinity();
  double z_max = std::numeric_limits<double>::infinity();
  double capacity_mass = 0.0;  // ρ₀ × area [kg/m] (3-D: × volume [kg]), for the fill ratio
};

struct Scenario {
  std::string type;
  SolverSetup setup;
  Particles particles;
  double end_time = 1.0;
  double stiffness_scale = 1.0;
  Gauge gauge;
  // What the user should know before trusting the run (printed by `simulate`).
  std::vector<std::string> warnings;
};

Scenario build_scenario(const config::Config& config);

// The keys that define the physics (every key but output.*, restart.*, time.end,
// scenario.name, and solver.threads and solver.neighbour_skin, which do not change a bit
// of the result): a restart must agree with its snapshot on all of them.
bool is_physics_key(const std::string& key);

}  // namespace grainflow::sph
