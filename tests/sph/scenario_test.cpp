// The scenario files resolve and build; bad input ends in a ConfigError naming the key.
#include <catch2/catch.hpp>
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <string>

#include <Eigen/Core>

#include "grainflow/common/error.h"
#include "grainflow/sph/run.h"
#include "grainflow/sph/scenario.h"
#include "scenario_files.h"

using namespace grainflow;
using config::Config;
using config::Override;

namespace {

Config resolve(const std::string& file, std::vector<Override> overrides) {
  return sph::test::resolve_scenario(file, std::move(overrides));
}

// The message of the ConfigError that building `file` with `overrides` throws.
std::string error_of(const std::string& file, std::vector<Override> overrides) {
  try {
    sph::build_scenario(resolve(file, std::move(overrides)));
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST_CASE("every bundled scenario builds", "[sph][scenario]") {
  struct Expect {
    const char* file;
    const char* type;
    std::size_t min_particles;
  };
  for (Expect e : {Expect{"column_collapse.toml", "column_collapse", 3000},
                   Expect{"die_filling.toml", "die_filling", 1000},
                   Expect{"die_filling_tungsten_carbide.toml", "die_filling", 40000},
                   Expect{"silo_discharge.toml", "silo_discharge", 7000},
                   Expect{"column_collapse_axisymmetric.toml", "column_collapse", 400}}) {
    INFO(e.file);
    const sph::Scenario s = sph::build_scenario(resolve(e.file, {}));
    CHECK(s.type == e.type);
    CHECK(s.particles.size() >= e.min_particles);
    CHECK_FALSE(s.setup.walls.empty());
  }
  for (Expect e : {Expect{"column_collapse_3d.toml", "column_collapse", 3000},
                   Expect{"conical_hopper_3d.toml", "custom", 6000}}) {
    INFO(e.file);
    const sph::Scenario s = sph::build_scenario(resolve(e.file, {}));
    CHECK(s.type == e.type);
    CHECK(s.particles.dim == 3);
    CHECK(s.particles.size() >= e.min_particles);
    CHECK(s.setup.params.geometry == sph::Geometry::three_d);
    CHECK_FALSE(s.setup.walls_3d.empty());
    CHECK(s.setup.walls.empty());
  }
  // The quarter of the 3-D column: the particles of the whole cylinder with x, z > 0.
  const sph::Scenario whole = sph::build_scenario(resolve("column_collapse_3d.toml", {}));
  const sph::Scenario quarter = sph::build_scenario(
      resolve("column_collapse_3d.toml", {{"column.symmetry", "quarter", "--column.symmetry"}}));
  CHECK(4 * quarter.particles.size() == whole.particles.size());
  CHECK(quarter.setup.walls_3d.size() == 3);
  const sph::Scenario silo = sph::build_scenario(resolve("silo_discharge.toml", {}));
  CHECK(silo.setup.outlets.size() == 1);
  CHECK(std::holds_alternative<sph::Krieg>(silo.setup.materials[0].model));
  // Paper C's moduli scaled by 0.01.
  CHECK(silo.setup.materials[0].elastic.bulk_modulus == Approx(15e6 * 0.01));
  const sph::Scenario die = sph::build_scenario(resolve("die_filling.toml", {}));
  CHECK(die.gauge.active);
  CHECK(die.setup.walls[1].motion.passes.size() == 1);
}

TEST_CASE("bad scenarios name the key", "[sph][scenario]") {
  const std::string column = "column_collapse.toml";
  CHECK_THAT(error_of(column, {{"column.symmetry", "quarter", "--column.symmetry"}}),
             Catch::Contains("column.symmetry") && Catch::Contains("3d key"));
  CHECK_THAT(error_of("column_collapse_3d.toml", {{"walls.depth", "0.02", "--walls.depth"}}),
             Catch::Contains("walls.depth"));
  CHECK_THAT(error_of("silo_discharge.toml", {{"scenario.geometry", "3d", "--scenario.geometry"}}),
             Catch::Contains("scenario.type") && Catch::Contains("2-D only"));
  CHECK_THAT(error_of(column, {{"particles.spacing", "0", "--particles.spacing"}}),
             Catch::Contains("particles.spacing"));
  CHECK_THAT(error_of(column, {{"particles.spacing", "-0.001", "--particles.spacing"}}),
             Catch::Contains("particles.spacing"));
  CHECK_THAT(error_of(column, {{"material.friction_angle", "90", "--material.friction_angle"}}),
             Catch::Contains("material.friction_angle"));
  CHECK_THAT(error_of(column, {{"column.width", "0.8", "--column.width"}}),
             Catch::Contains("column.width"));
  CHECK_THAT(error_of(column, {{"solver.dt", "0.001", "--solver.dt"}}),
             Catch::Contains("solver.dt"));
  CHECK_THAT(error_of("die_filling.toml", {{"die.fill_height", "0.06", "--die.fill_height"}}),
             Catch::Contains("die.fill_height"));
  CHECK_THAT(error_of("silo_discharge.toml", {{"silo.fill_height", "0.4", "--silo.fill_height"}}),
             Catch::Contains("silo.fill_height"));
  // The gas phase needs the grains' density and size; the face friction needs a depth.
  CHECK_THAT(error_of(column, {{"gas.enabled", "true", "--gas.enabled"}}),
             Catch::Contains("gas.enabled"));
  CHECK_THAT(error_of("die_filling.toml",
                      {{"material.grain_density", "1000", "--material.grain_density"}}),
             Catch::Contains("material.grain_density"));
  CHECK_THAT(error_of("die_filling.toml", {{"walls.depth", "0", "--walls.depth"}}),
             Catch::Contains("walls.side_friction"));
  // The gas grid's depth is a 3d key, and a 3d gas grid needs it.
  CHECK_THAT(error_of("die_filling.toml", {{"gas.z_min", "-0.01", "--gas.z_min"}}),
             Catch::Contains("gas.z_min") && Catch::Contains("3d key"));
  CHECK_THAT(error_of("column_collapse_3d.toml", {{"gas.enabled", "true", ""},
                                                  {"material.grain_density", "2650", ""},
                                                  {"material.grain_diameter", "4e-4", ""}}),
             Catch::Contains("gas.z_min") && Catch::Contains("depth"));
  CHECK_THAT(error_of("die_filling_3d.toml", {{"gas.z_max", "-0.01", "--gas.z_max"}}),
             Catch::Contains("gas.z_max"));
  CHECK_THAT(error_of("die_filling.toml", {{"gas.x_max", "-1", "--gas.x_max"}}),
             Catch::Contains("gas.x_max"));
  // A K₀ outside the yield cone (φ 30°: 0.465 to 2.87), an inclined floor steeper than
  // 90°, a gate that opens after the run.
  CHECK_THAT(error_of(column, {{"initial.k0", "0.3", "--initial.k0"}}),
             Catch::Contains("initial.k0") && Catch::Contains("0.46"));
  CHECK_THAT(error_of(column, {{"solver.incline", "95", "--solver.incline"}}),
             Catch::Contains("solver.incline"));
  CHECK_THAT(error_of("silo_discharge.toml", {{"silo.gate_open", "40", "--silo.gate_open"}}),
             Catch::Contains("silo.gate_open"));
  // μ(I) needs the grains' size and density.
  CHECK_THAT(error_of(column, {{"material.mu_i_delta", "0.26", "--material.mu_i_delta"}}),
             Catch::Contains("material.mu_i_delta"));
  // Axisymmetry: no fill shoe, gas phase, side faces or tilt; the keys are named.
  const std::vector<config::Override> ring = {
      {"scenario.geometry", "axisymmetric", "--scenario.geometry"}};
  auto ring_and = [&](config::Override o) {
    std::vector<config::Override> v = ring;
    v.push_back(std::move(o));
    return v;
  };
  CHECK_THAT(error_of("die_filling.toml", ring), Catch::Contains("scenario.geometry"));
  CHECK_THAT(error_of("die_filling.toml", ring_and({"material.grain_density", "2000", ""})),
             Catch::Contains("scenario.geometry"));
  CHECK_THAT(error_of(column, ring_and({"walls.depth", "0.02", "--walls.depth"})),
             Catch::Contains("walls.depth"));
  CHECK_THAT(error_of(column, ring_and({"solver.incline", "10", "--solver.incline"})),
             Catch::Contains("solver.incline"));
  CHECK_THAT(error_of(column, ring_and({"gas.enabled", "true", "--gas.enabled"})),
             Catch::Contains("gas.enabled"));
  CHECK_THAT(error_of(column, {{"scenario.geometry", "spherical", "--scenario.geometry"}}),
             Catch::Contains("scenario.geometry"));
  // A hopper angle outside 0-90 degrees, or one whose walls rise above the silo's.
  CHECK_THAT(error_of("silo_discharge.toml", {{"silo.hopper_angle", "90", ""}}),
             Catch::Contains("silo.hopper_angle"));
  CHECK_THAT(error_of("silo_discharge.toml", {{"silo.hopper_angle", "5", ""}}),
             Catch::Contains("silo.hopper_angle") && Catch::Contains("silo.wall_height"));
  // A flow-rate window outside the run (the silo runs to 30 s).
  try {
    sph::run_options(resolve("silo_discharge.toml", {{"output.flow_window", "[5.0, 40.0]", ""}}));
    FAIL("no error");
  } catch (const ConfigError& e) {
    CHECK_THAT(std::string(e.what()), Catch::Contains("output.flow_window"));
  }
}

TEST_CASE("a hopper: sloping walls from the orifice, the fill above them", "[sph][scenario]") {
  for (const char* geometry : {"plane_strain", "axisymmetric"}) {
    INFO(geometry);
    const sph::Scenario s = sph::build_scenario(resolve(
        "silo_discharge.toml", {{"scenario.geometry", geometry, ""},
                                {"silo.hopper_angle", "30", ""},
                                {"silo.outlet_width", "0.04", ""},
                                {"silo.wall_height", "0.4", ""},
                                {"silo.fill_height", "0.35", ""}}));
    const sph::Wall& hopper = s.setup.walls[1];
    // From the orifice's edge (r = 20 mm, or the slot's right edge at x = 120 mm) up to
    // the silo wall at 30 degrees from the vertical.
    const Eigen::Vector2d rise = hopper.points[1] - hopper.points[0];
    CHECK(std::atan2(rise.x(), rise.y()) * 180.0 / std::numbers::pi == Approx(30.0));
    CHECK(hopper.points[0].y() == 0.0);
    // No particle below a hopper wall or within half a spacing of one.
    const double dx = s.setup.params.spacing;
    for (const sph::Wall& w : s.setup.walls)
      for (std::size_t i = 0; i < s.particles.size(); ++i) {
        const auto pr = sph::polyline_proximity(w.points, {s.particles.x[i], s.particles.y[i]});
        REQUIRE_FALSE((pr.covered && !pr.material_side));
        REQUIRE(pr.distance >= 0.5 * dx);
      }
    // The volume above the cone (or wedge) and below the fill's top, within a spacing's
    // band along the sloping walls.
    const double r0 = 0.02, r1 = 0.1, top = 0.08 / std::tan(std::numbers::pi / 6.0);
    double mass = 0.0;
    for (double m : s.particles.mass)
      mass += m;
    const double rho = s.setup.materials[0].density;
    // Axisymmetric: the cylinder less the solid under the cone, ∫ 2π r y_wall(r) dr.
    const double under_cone = 2.0 * std::numbers::pi * top / (r1 - r0) *
                              (r1 * r1 * r1 / 3.0 - r0 * r1 * r1 / 2.0 + r0 * r0 * r0 / 6.0);
    const double volume = std::string(geometry) == "axisymmetric"
                              ? std::numbers::pi * r1 * r1 * 0.35 - under_cone
                              : 0.2 * 0.35 - 2.0 * 0.5 * (r1 - r0) * top;
    CHECK(mass / (rho * volume) == Approx(1.0).epsilon(0.05));
  }
}

TEST_CASE("geostatic start, incline, initial velocity and gate from the keys", "[sph][scenario]") {
  // The default K₀ is Jaky's 1 − sin φ (30°: 0.5, kept within 90 % of the cone's
  // opening: 0.5007), not the elastic ν/(1 − ν) = 0.425.
  const sph::Scenario column = sph::build_scenario(resolve("column_collapse.toml", {}));
  const sph::Particles& p = column.particles;
  CHECK(p.sxx[0] / p.syy[0] == Approx(0.5).margin(0.001));
  const sph::Scenario tilted = sph::build_scenario(
      resolve("column_collapse.toml", {{"solver.incline", "30", "--solver.incline"},
                                       {"initial.velocity_x", "0.5", "--initial.velocity_x"}}));
  CHECK(tilted.setup.params.gravity_x == Approx(9.81 * 0.5));
  CHECK(tilted.setup.params.gravity_y == Approx(-9.81 * std::sqrt(3.0) / 2.0));
  CHECK(tilted.particles.vx[0] == 0.5);
  // The geostatic stress of the floor-normal part of gravity.
  CHECK(tilted.particles.syy[0] / p.syy[0] == Approx(std::sqrt(3.0) / 2.0));
  const sph::Scenario silo = sph::build_scenario(
      resolve("silo_discharge.toml", {{"silo.gate_open", "0.5", "--silo.gate_open"}}));
  REQUIRE(silo.setup.walls.size() == 3);
  CHECK(silo.setup.walls[2].name == "gate");
  CHECK(silo.setup.walls[2].removed_at == 0.5);
}

TEST_CASE("paper A's rig is in air, between faces", "[sph][scenario]") {
  const sph::Scenario die = sph::build_scenario(resolve("die_filling.toml", {}));
  const sph::GasParams& g = die.setup.gas;
  CHECK(g.enabled);
  CHECK(die.setup.materials[0].grain_diameter == Approx(397e-6));
  // The grid spans the die and a shoe width either side, with the plate on cell faces
  // and its top in the shoe's head space (fill 30 mm, lid 55 mm).
  CHECK(g.x_min <= die.gauge.x_min - 0.05 + 1e-12);
  CHECK(g.x_max >= die.gauge.x_max + 0.05 - 1e-12);
  CHECK(g.y_min < die.gauge.y_min);
  CHECK(std::remainder(g.y_min, g.cell) == Approx(0.0).margin(1e-12));
  CHECK(g.y_max > 0.03);
  CHECK(g.y_max < 0.055);
  CHECK(die.setup.side_faces.depth == Approx(0.02));
  CHECK(die.setup.side_faces.moving_wall == 1);
  // Off for the other scenarios unless asked for.
  CHECK_FALSE(sph::build_scenario(resolve("column_collapse.toml", {})).setup.gas.enabled);
}

TEST_CASE("the 3-D die filling is in air, its grid's faces on the rig's surfaces",
          "[sph][scenario][3d]") {
  const sph::Scenario die = sph::build_scenario(resolve("die_filling_3d.toml", {}));
  const sph::GasParams& g = die.setup.gas;
  CHECK(g.enabled);
  REQUIRE(g.cell == Approx(0.004));
  // The plate's top, the die's walls (x 55 and 75 mm) and its faces (z 0 and 20 mm) lie
  // on cell faces, whole numbers of cells from the grid's corner.
  const auto on_face = [&](double v, double origin) {
    return std::abs(std::remainder(v - origin, g.cell)) < 1e-9;
  };
  CHECK(on_face(0.0, g.y_min));
  CHECK(on_face(0.055, g.x_min));
  CHECK(on_face(0.075, g.x_min));
  CHECK(on_face(0.0, g.z_min));
  CHECK(on_face(0.02, g.z_min));
  CHECK(g.y_min < -0.024);  // below the die's floor
  CHECK(g.z_min < -0.004);  // open air beyond the shoe's faces
  CHECK(g.z_max > 0.024);
  CHECK(g.y_max > 0.03);  // in the shoe's head space
  CHECK(g.y_max < 0.055);
}

TEST_CASE("missing material parameters name the key", "[sph][scenario]") {
  const auto schema = sph::scenario_schema();
  const std::string base =
      "[material]\nmodel = \"krieg\"\ndensity = 1000.0\nbulk_modulus = 15e6\n"
      "shear_modulus = 7e6\na0 = 0.0\na1 = 0.0\n[time]\nend = 1.0\n[output]\nfile = \"x.h5\"\n";
  try {
    sph::build_scenario(Config::resolve_text(schema, base, "krieg.toml"));
    FAIL("no error");
  } catch (const ConfigError& e) {
    CHECK_THAT(std::string(e.what()), Catch::Contains("material.a2"));
  }
  const std::string no_bulk =
      "[material]\ndensity = 1000.0\nshear_modulus = 7e6\nfriction_angle = 30.0\n"
      "[time]\nend = 1.0\n[output]\nfile = \"x.h5\"\n";
  try {
    sph::build_scenario(Config::resolve_text(schema, no_bulk, "dp.toml"));
    FAIL("no error");
  } catch (const ConfigError& e) {
    CHECK_THAT(std::string(e.what()), Catch::Contains("material.bulk_modulus"));
  }
  const std::string no_phi =
      "[material]\ndensity = 1000.0\nbulk_modulus = 15e6\nshear_modulus = 7e6\n"
      "[time]\nend = 1.0\n[output]\nfile = \"x.h5\"\n";
  try {
    sph::build_scenario(Config::resolve_text(schema, no_phi, "dp.toml"));
    FAIL("no error");
  } catch (const ConfigError& e) {
    CHECK_THAT(std::string(e.what()), Catch::Contains("material.friction_angle"));
  }
}

namespace {

// The bundled column collapse, silo and die filling written as custom rigs: the same
// walls, outlets, gauge and particles (the presets are rigs of this form).
const char* kCustomColumn = R"(
[scenario]
type = "custom"
[particles]
spacing = 0.0025
[material]
name = "sand"
density = 1540.0
bulk_modulus = 15e6
shear_modulus = 7e6
friction_angle = 30.0
stiffness_scale = 0.01
[walls]
friction = 0.6
[time]
end = 0.6
[rig]
domain = [-0.06, 0.72, -0.07, 0.5]
[[rig.walls]]
name = "back wall and floor"
points = [0.0, 0.3, 0.0, 0.0, 0.6, 0.0]
[[rig.blocks]]
box = [0.0, 0.0, 0.2, 0.1]
)";

sph::Scenario custom(const std::string& text, std::vector<Override> overrides = {}) {
  overrides.push_back({"output.file", "unused.h5", "-o"});
  return sph::build_scenario(
      Config::resolve_text(sph::scenario_schema(), text, "rig.toml", overrides));
}

std::string custom_error(const std::string& text, std::vector<Override> overrides = {}) {
  try {
    custom(text, std::move(overrides));
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

void check_same(const sph::Scenario& a, const sph::Scenario& b) {
  REQUIRE(a.setup.walls.size() == b.setup.walls.size());
  for (std::size_t w = 0; w < a.setup.walls.size(); ++w) {
    CHECK(a.setup.walls[w].name == b.setup.walls[w].name);
    REQUIRE(a.setup.walls[w].points.size() == b.setup.walls[w].points.size());
    for (std::size_t q = 0; q < a.setup.walls[w].points.size(); ++q)
      CHECK((a.setup.walls[w].points[q] - b.setup.walls[w].points[q]).norm() < 1e-12);
    CHECK(a.setup.walls[w].friction == b.setup.walls[w].friction);
    CHECK(a.setup.walls[w].acts_beyond_ends == b.setup.walls[w].acts_beyond_ends);
    CHECK(a.setup.walls[w].removed_at == b.setup.walls[w].removed_at);
    REQUIRE(a.setup.walls[w].motion.passes.size() == b.setup.walls[w].motion.passes.size());
    for (std::size_t q = 0; q < a.setup.walls[w].motion.passes.size(); ++q) {
      CHECK(a.setup.walls[w].motion.passes[q].distance == b.setup.walls[w].motion.passes[q].distance);
      CHECK(a.setup.walls[w].motion.passes[q].start_time ==
            b.setup.walls[w].motion.passes[q].start_time);
    }
  }
  REQUIRE(a.setup.outlets.size() == b.setup.outlets.size());
  for (std::size_t o = 0; o < a.setup.outlets.size(); ++o) {
    CHECK(a.setup.outlets[o].x_min == b.setup.outlets[o].x_min);
    CHECK(a.setup.outlets[o].y_max == Approx(b.setup.outlets[o].y_max).margin(1e-15));
  }
  CHECK(a.gauge.active == b.gauge.active);
  CHECK(a.gauge.capacity_mass == Approx(b.gauge.capacity_mass).epsilon(1e-12));
  const sph::Particles &p = a.particles, &q = b.particles;
  REQUIRE(p.size() == q.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    REQUIRE(p.x[i] == q.x[i]);
    REQUIRE(p.y[i] == q.y[i]);
    REQUIRE(p.mass[i] == q.mass[i]);
    REQUIRE(p.syy[i] == q.syy[i]);
    REQUIRE(p.sxx[i] == q.sxx[i]);
    REQUIRE(p.id[i] == q.id[i]);
  }
}

}  // namespace

TEST_CASE("a spacing written to seven digits fills whole rows", "[sph][scenario]") {
  // 50 mm / 0.001666667 m = 29.99998 spacings: 30 across, as the custom blocks' and the 3-D
  // fill's centre-inside rule gives (a plain floor gave 29, a column 3.3 % narrower).
  const sph::Scenario s = sph::build_scenario(resolve(
      "column_collapse.toml", {{"particles.spacing", "0.001666667", ""},
                               {"column.width", "0.05", ""},
                               {"column.height", "0.05", ""}}));
  CHECK(s.particles.size() == 900);
  const double right = *std::max_element(s.particles.x.begin(), s.particles.x.end());
  CHECK(right + 0.5 * 0.001666667 == Approx(0.05).margin(1e-6));
  // A length a whole spacing short of the next row still holds one row less.
  const sph::Scenario short_column = sph::build_scenario(resolve(
      "column_collapse.toml", {{"particles.spacing", "0.001666667", ""},
                               {"column.width", "0.0499", ""},
                               {"column.height", "0.05", ""}}));
  CHECK(short_column.particles.size() == 29 * 30);
}

TEST_CASE("the bundled rigs are custom rigs: the same walls and particles", "[sph][scenario]") {
  check_same(custom(kCustomColumn), sph::build_scenario(resolve("column_collapse.toml", {})));
  // Axisymmetric: the axis, and a floor through it from 8 spacings beyond.
  std::string ring = kCustomColumn;
  ring = ring.substr(0, ring.find("[[rig.walls]]")) + R"(
[[rig.walls]]
name = "axis"
points = [0.0, 0.3, 0.0, 0.0]
friction = 0.0
[[rig.walls]]
name = "floor"
points = [-0.02, 0.0, 0.6, 0.0]
[[rig.blocks]]
box = [0.0, 0.0, 0.2, 0.1]
)";
  check_same(custom(ring, {{"scenario.geometry", "axisymmetric", ""}}),
             sph::build_scenario(
                 resolve("column_collapse.toml", {{"scenario.geometry", "axisymmetric", ""}})));
  // Paper C's silo with its gate.
  const char* silo = R"(
[scenario]
type = "custom"
[particles]
spacing = 0.0025
[material]
model = "krieg"
density = 1000.0
bulk_modulus = 15e6
shear_modulus = 7e6
a0 = 0.0
a1 = 0.0
a2 = 0.5
stiffness_scale = 0.01
[time]
end = 16.0
[rig]
domain = [-0.1, 0.3, -0.109, 0.4]
[[rig.walls]]
name = "left wall and floor"
points = [0.0, 0.3, 0.0, 0.0, 0.09, 0.0]
[[rig.walls]]
name = "right wall and floor"
points = [0.11, 0.0, 0.2, 0.0, 0.2, 0.3]
[[rig.walls]]
name = "gate"
points = [0.09, 0.0, 0.11, 0.0]
removed_at = 1.0
[[rig.outlets]]
box = [-0.1, 0.3, -0.009]
[[rig.blocks]]
box = [0.0, 0.0, 0.2, 0.25]
)";
  check_same(custom(silo),
             sph::build_scenario(resolve("silo_discharge.toml", {{"silo.gate_open", "1.0", ""}})));
}

TEST_CASE("bad custom rigs name the table and the key", "[sph][scenario]") {
  const std::string head = std::string(kCustomColumn).substr(0, std::string(kCustomColumn).find("[rig]"));
  const std::string wall = "[[rig.walls]]\npoints = [0.0, 0.3, 0.0, 0.0, 0.6, 0.0]\n";
  CHECK_THAT(custom_error(head + wall + "[[rig.blocks]]\nbox = [0.0, 0.0, 0.2, 0.1]\n"),
             Catch::Contains("rig.domain"));
  const std::string top = head + "[rig]\ndomain = [-0.1, 0.7, -0.1, 0.5]\n" + wall;
  CHECK_THAT(custom_error(top), Catch::Contains("rig.blocks"));
  // A block through a wall, a block with both shapes, a polygon of two points.
  CHECK_THAT(custom_error(top + "[[rig.blocks]]\nbox = [-0.05, 0.0, 0.1, 0.1]\n"),
             Catch::Contains("rig.toml:") && Catch::Contains("rig.blocks[1].box") &&
                 Catch::Contains("overlaps the wall 'wall 1'"));
  CHECK_THAT(custom_error(top + "[[rig.blocks]]\nbox = [0, 0, 0.1, 0.1]\npolygon = [0, 0, 1, 0, 1, 1]\n"),
             Catch::Contains("rig.blocks[1]") && Catch::Contains("either box or polygon"));
  CHECK_THAT(custom_error(top + "[[rig.blocks]]\npolygon = [0.01, 0.01, 0.1, 0.01]\n"),
             Catch::Contains("rig.blocks[1].polygon") && Catch::Contains("3 points"));
  // A motion missing a part, an unknown key in a table, an axisymmetric block across the axis.
  CHECK_THAT(custom_error(top + "[[rig.walls]]\npoints = [0.3, 0.2, 0.3, 0.1]\npass_distance = [0.1]\n"
                                "[[rig.blocks]]\nbox = [0, 0, 0.1, 0.1]\n"),
             Catch::Contains("rig.walls[2].pass_start"));
  CHECK_THAT(custom_error(top + "[[rig.blocks]]\nbox = [0, 0, 0.1, 0.1]\nvelocty = [1, 0]\n"),
             Catch::Contains("rig.blocks[1].velocty") && Catch::Contains("velocity"));
  CHECK_THAT(custom_error(head + "[rig]\ndomain = [-0.1, 0.7, -0.1, 0.5]\n"
                                 "[[rig.blocks]]\nbox = [-0.01, 0.0, 0.1, 0.1]\n",
                          {{"scenario.geometry", "axisymmetric", ""}}),
             Catch::Contains("rig.blocks[1].box") && Catch::Contains("axis"));
}

namespace {

// A small 3-D custom rig: a box floor, a moving shoe-like plane, a cuboid block.
const char* kCustom3d = R"(
[scenario]
type = "custom"
geometry = "3d"
[particles]
spacing = 0.005
[material]
name = "sand"
density = 1540.0
bulk_modulus = 15e6
shear_modulus = 7e6
friction_angle = 30.0
stiffness_scale = 0.01
[time]
end = 0.5
[rig]
domain = [-0.05, 0.3, -0.05, 0.2]
domain_z = [-0.05, 0.1]
[[rig.walls]]
name = "floor"
shape = "plane"
point = [0.0, 0.0, 0.0]
normal = [0.0, 1.0, 0.0]
[[rig.blocks]]
cuboid = [0.0, 0.0, 0.0, 0.05, 0.05, 0.05]
)";

const char* kPusher = R"(
[[rig.walls]]
name = "pusher"
shape = "plane"
point = [-0.01, 0.0, 0.0]
normal = [1.0, 0.0, 0.0]
)";

}  // namespace

TEST_CASE("3d custom rigs: moving walls and bad tables", "[sph][scenario][3d]") {
  const std::string rig = kCustom3d;
  const sph::Scenario s = custom(rig + kPusher +
                                 "direction = [2.0, 0.0, 0.0]\npass_start = [0.1, 0.5]\n"
                                 "pass_distance = [0.05, -0.05]\npass_speed = [0.2, 0.2]\n"
                                 "pass_acceleration = [5.0, 5.0]\n");
  REQUIRE(s.setup.walls_3d.size() == 2);
  const sph::WallMotion3& motion = s.setup.walls_3d[1].motion;
  CHECK_FALSE(s.setup.walls_3d[0].motion.moves());
  REQUIRE(motion.passes.size() == 2);
  CHECK((motion.direction - Eigen::Vector3d::UnitX()).norm() < 1e-15);
  CHECK(motion.passes[1].distance == -0.05);
  CHECK(sph::wall_displacement(motion, 0.45).x() == Approx(0.05));  // 0.29 s per pass
  CHECK(sph::wall_displacement(motion, 1.0).norm() < 1e-15);  // forward and back
  CHECK_THAT(custom_error(rig + kPusher + "direction = [1.0, 0.0]\npass_start = [0.1]\n"
                                          "pass_distance = [0.05]\npass_speed = [0.2]\n"
                                          "pass_acceleration = [5.0]\n"),
             Catch::Contains("rig.walls[2].direction") && Catch::Contains("3 components"));
  CHECK_THAT(custom_error(rig + kPusher + "pass_distance = [0.05]\n"),
             Catch::Contains("rig.walls[2].pass_start"));
  CHECK_THAT(custom_error(rig + kPusher + "direction = [0.0, 0.0, 1.0]\n"),
             Catch::Contains("rig.walls[2].direction") && Catch::Contains("without passes"));
  CHECK_THAT(custom_error(rig + "[[rig.walls]]\npoints = [0.0, 0.3, 0.0, 0.0]\n"),
             Catch::Contains("rig.walls[2].points") && Catch::Contains("2-D wall"));
  CHECK_THAT(custom_error(rig + "[[rig.walls]]\nshape = \"box\"\nmin = [0.0, 0.0, 0.0]\n"),
             Catch::Contains("rig.walls[2].shape") && Catch::Contains("needs max"));
  // In air: the grid takes the domain's x and y and the keys' depth; a gate is refused.
  const std::vector<Override> air = {{"gas.enabled", "true", ""},
                                     {"material.grain_density", "2650", ""},
                                     {"material.grain_diameter", "4e-4", ""},
                                     {"gas.z_min", "-0.01", ""},
                                     {"gas.z_max", "0.06", ""}};
  const sph::GasParams g = custom(rig, air).setup.gas;
  CHECK(g.enabled);
  CHECK(g.x_min == -0.05);
  CHECK(g.y_max == 0.2);
  CHECK(g.z_max == 0.06);
  CHECK_THAT(custom_error(rig + kPusher + "removed_at = 0.1\n", air),
             Catch::Contains("rig.walls[2].removed_at") && Catch::Contains("gas"));
}

namespace {

// A box [lo, hi] as an ASCII STL of 12 facets facing outward; `facets` fewer leaves it
// open.
void write_box_stl(const std::filesystem::path& path, const Eigen::Vector3d& lo,
                   const Eigen::Vector3d& hi, int facets = 12) {
  std::ofstream out(path);
  out.precision(17);
  out << "solid box\n";
  int written = 0;
  for (int a = 0; a < 3; ++a)
    for (int side : {-1, 1}) {
      int u = (a + 1) % 3, v = (a + 2) % 3;
      if (side < 0)
        std::swap(u, v);
      auto corner = [&](int i, int j) {
        Eigen::Vector3d p;
        p[a] = side < 0 ? lo[a] : hi[a];
        p[u] = i ? hi[u] : lo[u];
        p[v] = j ? hi[v] : lo[v];
        return p;
      };
      for (const auto& t : {std::array{corner(0, 0), corner(1, 0), corner(1, 1)},
                            std::array{corner(0, 0), corner(1, 1), corner(0, 1)}}) {
        if (written++ >= facets)
          continue;
        out << "facet normal 0 0 0\nouter loop\n";
        for (const Eigen::Vector3d& p : t)
          out << "vertex " << p.x() << " " << p.y() << " " << p.z() << "\n";
        out << "endloop\nendfacet\n";
      }
    }
  out << "endsolid box\n";
}

// A 3-D custom rig with one wall and one block, written as `name` in `dir`.
std::filesystem::path write_rig(const std::filesystem::path& dir, const std::string& name,
                                const std::string& wall, const std::string& block,
                                const std::string& geometry = "3d") {
  std::ofstream(dir / name) << "[scenario]\ntype = \"custom\"\ngeometry = \"" << geometry << R"("
[particles]
spacing = 0.005
[material]
density = 1540.0
bulk_modulus = 15e6
shear_modulus = 7e6
friction_angle = 30.0
stiffness_scale = 0.01
[time]
end = 0.1
[output]
file = "unused.h5"
[rig]
domain = [-0.05, 0.15, -0.05, 0.15]
)" << (geometry == "3d" ? "domain_z = [-0.05, 0.15]\n" : "")
                            << "[[rig.walls]]\n" << wall << "[[rig.blocks]]\n" << block;
  return dir / name;
}

sph::Scenario build_file(const std::filesystem::path& file) {
  return sph::build_scenario(Config::resolve(sph::scenario_schema(), file, {}));
}

std::string build_error(const std::filesystem::path& file) {
  try {
    build_file(file);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST_CASE("3-D mesh walls from STL files: the keys and bad input", "[sph][scenario][mesh]") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() /
                       ("grainflow-scenario-mesh-" + std::to_string(std::random_device{}()));
  fs::create_directories(dir / "parts");
  struct Cleanup {
    fs::path dir;
    ~Cleanup() {
      std::error_code ignored;
      fs::remove_all(dir, ignored);
    }
  } cleanup{dir};
  // A die in millimetres, 42 × 62 × 42, in a folder beside the scenario files (relative to
  // their folder).
  write_box_stl(dir / "parts" / "die.stl", {-1, -1, -1}, {41, 61, 41});
  const std::string die = "name = \"die\"\nshape = \"mesh\"\nfile = \"parts/die.stl\"\n"
                          "scale = 0.001\noffset = [0.01, 0.0, 0.01]\n";
  const std::string fill = "cuboid = [0.01, 0.0, 0.01, 0.05, 0.04, 0.05]\n";
  const sph::Scenario in_die = build_file(write_rig(dir, "die.toml", die + "inside = true\n", fill));
  REQUIRE(in_die.setup.walls_3d.size() == 1);
  const sph::Wall3& w = in_die.setup.walls_3d[0];
  CHECK(w.shape == sph::Wall3::Shape::mesh);
  CHECK(w.name == "die");
  CHECK(w.material_inside);
  REQUIRE(w.mesh);
  CHECK(w.mesh->mesh().triangles.size() == 12);
  CHECK((w.mesh->min() - Eigen::Vector3d(0.009, -0.001, 0.009)).norm() < 1e-15);
  CHECK((w.mesh->max() - Eigen::Vector3d(0.051, 0.061, 0.051)).norm() < 1e-15);
  // The same as the built-in box.
  const std::string box =
      "shape = \"box\"\nmin = [0.009, -0.001, 0.009]\nmax = [0.051, 0.061, 0.051]\n";
  const sph::Scenario in_box = build_file(write_rig(dir, "box.toml", box, fill));
  CHECK(in_die.particles.size() == in_box.particles.size());
  CHECK(in_die.particles.size() == 8 * 8 * 8);

  // Material overlapping the die's walls is refused, or clipped to them.
  const std::string wide = "cuboid = [0.0, 0.0, 0.0, 0.06, 0.04, 0.06]\n";
  CHECK_THAT(build_error(write_rig(dir, "over.toml", die + "inside = true\n", wide)),
             Catch::Contains("rig.blocks[1].cuboid") && Catch::Contains("overlaps the wall 'die'"));
  const sph::Scenario clipped =
      build_file(write_rig(dir, "clip.toml", die + "inside = true\n", wide + "clip_to_walls = true\n"));
  const sph::Scenario clipped_box = build_file(write_rig(dir, "clip_box.toml", box, wide + "clip_to_walls = true\n"));
  CHECK(clipped.particles.size() == clipped_box.particles.size());
  CHECK(clipped.particles.size() < 12 * 8 * 12);

  // By default the mesh is the solid and the material lies outside: a block through it,
  // and one far inside it (detected all the same), are refused; clipped, the block
  // keeps only what lies outside.
  CHECK_FALSE(build_file(write_rig(dir, "post.toml", die, "cuboid = [0.06, 0.0, 0.0, 0.1, 0.04, 0.04]\n"))
                  .setup.walls_3d[0]
                  .material_inside);
  CHECK_THAT(build_error(write_rig(dir, "through.toml", die, wide)),
             Catch::Contains("overlaps the wall 'die'"));
  CHECK_THAT(build_error(write_rig(dir, "deep.toml", die, "cuboid = [0.025, 0.02, 0.025, 0.035, 0.03, 0.035]\n")),
             Catch::Contains("overlaps the wall 'die'"));
  const sph::Scenario around =
      build_file(write_rig(dir, "around.toml", die, wide + "clip_to_walls = true\n"));
  CHECK(around.particles.size() + clipped.particles.size() < 12 * 8 * 12);
  for (std::size_t i = 0; i < around.particles.size(); ++i) {
    const Eigen::Vector3d p(around.particles.x[i], around.particles.y[i], around.particles.z[i]);
    CHECK(sph::surface_distance(around.setup.walls_3d[0], p).distance >= 0.0025 - 1e-12);
  }

  // Bad input names the key.
  CHECK_THAT(build_error(write_rig(dir, "missing.toml", "shape = \"mesh\"\nfile = \"nowhere.stl\"\n", fill)),
             Catch::Contains("rig.walls[1].file") && Catch::Contains("nowhere.stl") &&
                 Catch::Contains("cannot be opened"));
  std::ofstream(dir / "notes.stl") << "These are notes about a die, not a mesh; long enough to "
                                      "be taken for a binary STL if it were one.\n";
  CHECK_THAT(build_error(write_rig(dir, "notes.toml", "shape = \"mesh\"\nfile = \"notes.stl\"\n", fill)),
             Catch::Contains("rig.walls[1].file") && Catch::Contains("not an STL"));
  write_box_stl(dir / "open.stl", {0, 0, 0}, {40, 60, 40}, 11);
  CHECK_THAT(build_error(write_rig(dir, "open.toml", "shape = \"mesh\"\nfile = \"open.stl\"\n", fill)),
             Catch::Contains("rig.walls[1].file") && Catch::Contains("not closed") &&
                 Catch::Contains("3 open edges"));
  CHECK_THAT(build_error(write_rig(dir, "nofile.toml", "shape = \"mesh\"\n", fill)),
             Catch::Contains("rig.walls[1].shape") && Catch::Contains("needs file"));
  CHECK_THAT(build_error(write_rig(dir, "scale.toml", box + "scale = 0.001\n", fill)),
             Catch::Contains("rig.walls[1].scale") && Catch::Contains("mesh"));
  std::string zero = die;
  zero.replace(zero.find("scale = 0.001"), 13, "scale = 0.0");
  CHECK_THAT(build_error(write_rig(dir, "zero.toml", zero, fill)),
             Catch::Contains("scale"));
  CHECK_THAT(build_error(write_rig(dir, "plane.toml",
                                   "points = [0.0, 0.0, 0.1, 0.0]\nfile = \"parts/die.stl\"\n",
                                   "box = [0.0, 0.0, 0.05, 0.05]\n", "plane_strain")),
             Catch::Contains("rig.walls[1].file") && Catch::Contains("3d key in a 2-D"));
}
