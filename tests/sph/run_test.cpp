// Running a scenario with output: snapshots, XDMF and CSV are written; a restart from a
// snapshot reproduces the uninterrupted run bitwise; a restart from another scenario's
// file is refused naming the key that differs.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "grainflow/common/error.h"
#include "grainflow/sph/run.h"
#include "scenario_files.h"
#include "series_csv.h"

using namespace grainflow;
using config::Config;
using config::Override;

namespace {

using sph::test::kScenarios;

// A small, quick column collapse (dx = 5 mm, 200 particles).
Config small_column(const std::string& out, std::vector<Override> extra = {}) {
  std::vector<Override> o = {{"output.file", out, "-o"},
                             {"particles.spacing", "0.005", ""},
                             {"column.width", "0.05", ""},
                             {"column.height", "0.1", ""},
                             {"time.end", "0.03", ""},
                             {"output.snapshot_every", "100", ""},
                             {"output.snapshot_interval", "0", ""}};
  o.insert(o.end(), extra.begin(), extra.end());
  return Config::resolve(sph::scenario_schema(), kScenarios / "column_collapse.toml", o);
}

sph::RunSummary run(const Config& c) {
  sph::RunOptions o = sph::run_options(c);
  o.progress = false;
  return sph::run_simulation(sph::build_scenario(c), c, o);
}

}  // namespace

TEST_CASE("snapshots, sidecar and time series", "[sph][run]") {
  const Config c = small_column("run_a.h5");
  const sph::RunSummary s = run(c);
  CHECK(s.time >= 0.03);
  CHECK(s.snapshots >= 3);
  CHECK(std::filesystem::exists("run_a.xmf"));
  const sph::test::SeriesCsv csv("run_a.csv");
  CHECK(csv.names.front() == "time [s]");
  CHECK(csv.rows.size() > 5);
  REQUIRE(!csv.rows.empty());
  // At the start the block of 10 columns (5 mm) reaches 50 mm; 99 % of its mass lies in
  // all ten columns, so the mass front is the block's edge too.
  CHECK(csv.value(0, "mass_front [m]") == Approx(0.05).margin(1e-12));
  CHECK(csv.value(0, "front [m]") == Approx(0.05).margin(1e-12));
  const sph::Snapshot last = sph::read_snapshot("run_a.h5", -1);
  CHECK(last.count == s.snapshots);
  CHECK(last.time == s.time);
  CHECK(last.particles.size() == 200);
  // At the end: the edge of the particle at which the mass summed from the back wall
  // reaches 99 %, from the snapshot: at most 1 % of the mass lies beyond it, at least 1 %
  // at or beyond it (the CSV's 10 digits give its reach to 1e-9 m). Never beyond the
  // farthest particle; it may lie beyond the connected front, where grains are free.
  const double end_mass_front = csv.last("mass_front [m]");
  double total = 0.0, beyond = 0.0, at_or_beyond = 0.0, nearest = 1e300;
  for (std::size_t i = 0; i < last.particles.size(); ++i) {
    const double reach = last.particles.x[i] + 0.0025, m = last.particles.mass[i];
    total += m;
    if (reach > end_mass_front + 1e-9)
      beyond += m;
    if (reach > end_mass_front - 1e-9)
      at_or_beyond += m;
    nearest = std::min(nearest, std::abs(reach - end_mass_front));
  }
  CHECK(nearest < 1e-9);  // the reach of a particle
  CHECK(beyond <= 0.01 * total * (1 + 1e-9));
  CHECK(at_or_beyond >= 0.01 * total * (1 - 1e-9));
  CHECK(end_mass_front > 0.05);
  CHECK(end_mass_front <= csv.last("runout [m]"));
  CHECK(csv.last("front [m]") <= csv.last("runout [m]"));
}

TEST_CASE("restart from a snapshot equals the uninterrupted run", "[sph][run]") {
  run(small_column("full.h5"));
  const Config restarted = small_column(
      "second_half.h5", {{"restart.file", "full.h5", ""}, {"restart.snapshot", "1", ""}});
  run(restarted);
  const sph::Snapshot a = sph::read_snapshot("full.h5", -1);
  const sph::Snapshot b = sph::read_snapshot("second_half.h5", -1);
  REQUIRE(sph::read_snapshot("full.h5", 1).step > 0);
  CHECK(a.step == b.step);
  CHECK(a.time == b.time);
  REQUIRE(a.particles.size() == b.particles.size());
  for (std::size_t i = 0; i < a.particles.size(); ++i) {
    REQUIRE(a.particles.id[i] == b.particles.id[i]);
    REQUIRE(a.particles.x[i] == b.particles.x[i]);
    REQUIRE(a.particles.vy[i] == b.particles.vy[i]);
    REQUIRE(a.particles.syy[i] == b.particles.syy[i]);
    REQUIRE(a.particles.plastic_strain[i] == b.particles.plastic_strain[i]);
  }
}

// The gas phase is solved every 10 steps and held in between: a restart from a snapshot
// taken between two solves must carry the held state (the snapshot's gas_state).
TEST_CASE("a restart with the gas phase equals the uninterrupted run", "[sph][run]") {
  const auto die = [](const std::string& out, std::vector<Override> extra) {
    std::vector<Override> o = {{"output.file", out, "-o"},
                               {"particles.spacing", "0.002", ""},
                               {"die.shoe_speed", "0.4", ""},
                               {"die.shoe_acceleration", "10", ""},
                               {"time.end", "0.1", ""},
                               {"output.snapshot_every", "1001", ""},
                               {"output.snapshot_interval", "0", ""}};
    o.insert(o.end(), extra.begin(), extra.end());
    return Config::resolve(sph::scenario_schema(), kScenarios / "die_filling.toml", o);
  };
  run(die("gas_full.h5", {}));
  run(die("gas_second.h5", {{"restart.file", "gas_full.h5", ""}, {"restart.snapshot", "1", ""}}));
  const sph::Snapshot a = sph::read_snapshot("gas_full.h5", -1);
  const sph::Snapshot b = sph::read_snapshot("gas_second.h5", -1);
  REQUIRE(sph::read_snapshot("gas_full.h5", 1).step == 1001);  // between two solves
  REQUIRE_FALSE(a.gas_state.empty());
  CHECK(a.step == b.step);
  CHECK(a.gas_state == b.gas_state);
  REQUIRE(a.particles.size() == b.particles.size());
  for (std::size_t i = 0; i < a.particles.size(); ++i) {
    REQUIRE(a.particles.x[i] == b.particles.x[i]);
    REQUIRE(a.particles.vy[i] == b.particles.vy[i]);
  }
}

// A rig as data (custom_hopper.toml at dx 5 mm) and an axisymmetric column: their
// configurations (tables included) travel in the file, and a restart is bitwise.
TEST_CASE("a custom rig and an axisymmetric run restart bitwise", "[sph][run]") {
  auto config = [](const std::string& file, const std::string& out,
                   std::vector<Override> extra) {
    std::vector<Override> o = {{"output.file", out, "-o"},
                               {"particles.spacing", "0.005", ""},
                               {"time.end", "0.03", ""},
                               {"output.snapshot_every", "100", ""},
                               {"output.snapshot_interval", "0", ""}};
    o.insert(o.end(), extra.begin(), extra.end());
    return Config::resolve(sph::scenario_schema(), kScenarios / file, o);
  };
  for (const auto& [file, extra] :
       {std::pair<std::string, std::vector<Override>>{"custom_hopper.toml",
                                                      {{"output.flow_window", "[0.0, 0.03]", ""}}},
        {"column_collapse_axisymmetric.toml", {}}}) {
    INFO(file);
    run(config(file, "rig_full.h5", extra));
    std::vector<Override> again = extra;
    again.push_back({"restart.file", "rig_full.h5", ""});
    again.push_back({"restart.snapshot", "1", ""});
    run(config(file, "rig_second.h5", again));
    const sph::Snapshot a = sph::read_snapshot("rig_full.h5", -1);
    const sph::Snapshot b = sph::read_snapshot("rig_second.h5", -1);
    REQUIRE(sph::read_snapshot("rig_full.h5", 1).step > 0);
    CHECK(a.step == b.step);
    REQUIRE(a.particles.size() == b.particles.size());
    for (std::size_t i = 0; i < a.particles.size(); ++i) {
      REQUIRE(a.particles.x[i] == b.particles.x[i]);
      REQUIRE(a.particles.vy[i] == b.particles.vy[i]);
      REQUIRE(a.particles.szz[i] == b.particles.szz[i]);
    }
  }
}

TEST_CASE("a restart file of another scenario is refused", "[sph][run]") {
  run(small_column("other.h5", {{"material.friction_angle", "35", ""}}));
  const Config c = small_column("never.h5", {{"restart.file", "other.h5", ""}});
  try {
    run(c);
    FAIL("no error");
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    CHECK_THAT(msg, Catch::Contains("restart.file"));
    CHECK_THAT(msg, Catch::Contains("material.friction_angle"));
  }
}

// The same in 3-D: the 3-D die filling (in air as bundled) at dx = 4 mm, restarted at
// step 101, between two gas solves.
TEST_CASE("a 3-D restart with the gas phase equals the uninterrupted run", "[sph][run][3d]") {
  const auto die = [](const std::string& out, std::vector<Override> extra) {
    std::vector<Override> o = {{"output.file", out, "-o"},
                               {"particles.spacing", "0.004", ""},
                               {"time.end", "0.12", ""},
                               {"output.snapshot_every", "101", ""},
                               {"output.snapshot_interval", "0", ""}};
    o.insert(o.end(), extra.begin(), extra.end());
    return Config::resolve(sph::scenario_schema(), kScenarios / "die_filling_3d.toml", o);
  };
  run(die("gas3d_full.h5", {}));
  run(die("gas3d_second.h5",
          {{"restart.file", "gas3d_full.h5", ""}, {"restart.snapshot", "1", ""}}));
  const sph::Snapshot a = sph::read_snapshot("gas3d_full.h5", -1);
  const sph::Snapshot b = sph::read_snapshot("gas3d_second.h5", -1);
  REQUIRE(sph::read_snapshot("gas3d_full.h5", 1).step == 101);  // between two solves
  REQUIRE(a.particles.dim == 3);
  REQUIRE_FALSE(a.gas_state.empty());
  CHECK(a.step == b.step);
  CHECK(a.gas_state == b.gas_state);
  REQUIRE(a.particles.size() == b.particles.size());
  for (std::size_t i = 0; i < a.particles.size(); ++i) {
    REQUIRE(a.particles.x[i] == b.particles.x[i]);
    REQUIRE(a.particles.z[i] == b.particles.z[i]);
    REQUIRE(a.particles.vy[i] == b.particles.vy[i]);
  }
}
