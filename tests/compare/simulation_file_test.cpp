// An SPH result as compare and render see it: an axisymmetric run is its r–z plane
// mirrored about the axis, each particle's volume its area in that plane (Δx² at the
// start), the mirrored particles with their own ids and radial velocity reversed, the
// walls mirrored with the material kept on their left, the axis no wall.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <set>

#include "grainflow/common/config.h"
#include "grainflow/compare/simulation_file.h"
#include "grainflow/sph/run.h"
#include "grainflow/sph/scenario.h"

using namespace grainflow;

TEST_CASE("an axisymmetric run is seen as its mirrored r-z plane", "[compare]") {
  const std::filesystem::path out =
      std::filesystem::temp_directory_path() / "grainflow_axisymmetric_view.h5";
  const double dx = 0.005;
  const config::Config c = config::Config::resolve(
      sph::scenario_schema(),
      std::filesystem::path(GRAINFLOW_SOURCE_DIR) / "data" / "scenarios" /
          "column_collapse_axisymmetric.toml",
      {{"particles.spacing", "0.005", ""},
       {"time.end", "0.02", ""},
       {"output.snapshot_interval", "0.01", ""},
       {"output.file", out.string(), "-o"}});
  sph::RunOptions o = sph::run_options(c);
  o.progress = false;
  o.threads = 1;
  const sph::Scenario scenario = sph::build_scenario(c);
  sph::run_simulation(scenario, c, o);

  const compare::SimulationSeries sim = compare::open_simulation(out);
  const compare::ParticleSnapshot first = sim.load(0), last = sim.load(sim.times.size() - 1);
  const std::size_t n = scenario.particles.size();
  REQUIRE(first.size() == 2 * n);
  std::set<std::int64_t> ids(last.id.begin(), last.id.end());
  CHECK(ids.size() == last.size());
  for (std::size_t i = 0; i < n; ++i) {
    CHECK(first.volume[i] == Approx(dx * dx).epsilon(1e-12));
    CHECK(last.x[n + i] == -last.x[i]);
    CHECK(last.vx[n + i] == -last.vx[i]);
    CHECK(last.vy[n + i] == last.vy[i]);
    CHECK(last.volume[n + i] == last.volume[i]);
    CHECK(last.id[n + i] == -(last.id[i] + 1));
  }
  // The floor and its image (the axis is gone); the image runs the other way.
  const compare::WallLines walls = sim.walls(0.0);
  REQUIRE(walls.size() == 2);
  CHECK(walls[0].front()[0] == -walls[1].back()[0]);
  CHECK(walls[0].back()[0] == -walls[1].front()[0]);
  for (const char* ext : {".h5", ".csv", ".xmf"}) {
    std::filesystem::path f = out;
    std::filesystem::remove(f.replace_extension(ext));
  }
}
