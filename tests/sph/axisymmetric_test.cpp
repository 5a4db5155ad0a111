// Axisymmetric SPH (solver.h, "Axisymmetry"), built from the scenario keys as a user
// builds it:
//  - a cylinder of sand at rest in a frictionless silo with a closed gate carries its
//    weight: the ring masses sum to ρ π R² H to round-off, the vertical stress of the rows
//    below mid-height is −ρ g depth within 4 %, the hoop stress equals the radial one
//    within 3 % (both K₀ σ_zz) on and off the axis, and the column stays at rest (a form
//    whose pair work did not match the stress update blew up within 0.05 s);
//  - paper C's axisymmetric column collapse of granular MOP (Krieg, a₂ = 0.5) at a = 0.5,
//    20 particles across the radius: the top stays at the initial height (Lube et al.
//    2004: h∞/ri = a for a < 1) within 5 %, and the runout lies between 60 % and 110 % of
//    their 1.24 a. It runs short (0.46, −26 %, at this spacing; docs/validation.md has
//    the table): the Krieg cone q = √(3a₂) p is φ = 30.6° in triaxial compression but 50°
//    in extension, the state of a radially spreading deposit;
//  - the time series and the result file say the whole body's units (kg, J, N).
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "grainflow/sph/run.h"
#include "grainflow/sph/scenario.h"
#include "scenario_files.h"
#include "series_csv.h"

using namespace grainflow;
using config::Config;
using config::Override;

namespace {

sph::Scenario build(const std::string& file, std::vector<Override> overrides) {
  return sph::build_scenario(sph::test::resolve_scenario(file, std::move(overrides)));
}

}  // namespace

TEST_CASE("axisymmetric cylinder at rest carries its weight", "[sph][axisymmetric]") {
  const double radius = 0.05, height = 0.1, rho = 1540.0, g = 9.81, dx = 0.0025;
  const sph::Scenario s = build(
      "column_collapse.toml", {{"scenario.type", "silo_discharge", ""},
                               {"scenario.geometry", "axisymmetric", ""},
                               {"silo.width", "0.1", ""},
                               {"silo.fill_height", "0.1", ""},
                               {"silo.wall_height", "0.12", ""},
                               {"silo.outlet_width", "0.01", ""},
                               {"silo.gate_open", "1.0", ""},
                               {"walls.friction", "0", ""},
                               {"time.end", "2.0", ""}});
  REQUIRE(s.setup.params.geometry == sph::Geometry::axisymmetric);
  sph::Solver solver(s.setup, s.particles);
  CHECK(solver.total_mass() == Approx(rho * std::numbers::pi * radius * radius * height).epsilon(1e-12));
  double max_ke = 0.0;
  while (solver.time() < 0.25) {
    solver.step();
    max_ke = std::max(max_ke, solver.kinetic_energy());
  }
  const sph::Particles& p = solver.particles();
  double max_speed = 0.0;
  double sv = 0.0, sv_expected = 0.0, hoop_axis = 0.0, radial_axis = 0.0, hoop = 0.0, radial = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    max_speed = std::max(max_speed, std::hypot(p.vx[i], p.vy[i]));
    if (p.y[i] < 0.1 * height || p.y[i] > 0.5 * height)
      continue;  // below mid-height, clear of the floor's first rows
    sv += p.syy[i];
    sv_expected += -rho * g * (height - p.y[i]);
    if (p.x[i] < dx) {
      hoop_axis += p.szz[i];
      radial_axis += p.sxx[i];
    } else {
      hoop += p.szz[i];
      radial += p.sxx[i];
    }
  }
  INFO("largest speed " << max_speed << " m/s, largest kinetic energy " << max_ke
                        << " J; sigma_zz / (-rho g depth) " << sv / sv_expected
                        << "; hoop/radial " << hoop / radial << ", on the axis "
                        << hoop_axis / radial_axis);
  CHECK(max_speed < 0.005);
  CHECK(max_ke < 1e-5);
  CHECK(sv / sv_expected == Approx(1.0).margin(0.04));
  CHECK(hoop / radial == Approx(1.0).margin(0.03));
  CHECK(hoop_axis / radial_axis == Approx(1.0).margin(0.03));
}

TEST_CASE("axisymmetric column collapse of granular MOP at a = 0.5", "[sph][axisymmetric]") {
  const double ri = 0.05, a = 0.5;
  const double end = 15.0 * std::sqrt(a * ri / 9.81);
  const std::filesystem::path out =
      std::filesystem::temp_directory_path() / "grainflow_axisymmetric_collapse.h5";
  std::vector<Override> keys = {{"column.width", "0.05", ""},
                                {"column.height", "0.025", ""},
                                {"column.floor_length", "0.3", ""},
                                {"time.end", std::to_string(end), ""},
                                {"output.snapshot_interval", "0", ""},
                                {"output.file", out.string(), "-o"}};
  const Config c = sph::test::resolve_scenario("column_collapse_axisymmetric.toml", keys);
  const sph::Scenario s = sph::build_scenario(c);
  sph::RunOptions o = sph::run_options(c);
  o.progress = false;
  o.threads = 1;
  const sph::RunSummary summary = sph::run_simulation(s, c, o);
  CHECK(summary.particles == s.particles.size());
  // The last row of the time series: front and height by their names; the units.
  const sph::test::SeriesCsv csv(o.series);
  // The units of an axisymmetric run's columns: the whole body's.
  for (const char* name :
       {"kinetic_energy [J]", "discharged_mass [kg]", "fy floor [N]", "base_load [N]"})
    CHECK(csv.column(name) < csv.names.size());
  auto column = [&](const std::string& name) { return csv.last(name); };
  const double front = column("front [m]"), top = column("height [m]");
  const double runout = (front - ri) / ri, law = 1.24 * a;
  INFO("(r - ri)/ri = " << runout << " (Lube et al. 2004: " << law << "), h/ri = " << top / ri
                        << " (" << a << ")");
  CHECK(runout > 0.6 * law);
  CHECK(runout < 1.1 * law);
  CHECK(top / ri == Approx(a).epsilon(0.05));
  CHECK(column("kinetic_energy [J]") < 1e-5);
  std::filesystem::remove(out);
  std::filesystem::remove(o.series);
  std::filesystem::path xmf = out;
  std::filesystem::remove(xmf.replace_extension(".xmf"));
}
