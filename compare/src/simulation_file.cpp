#include "grainflow/compare/simulation_file.h"

#include <cmath>
#include <memory>
#include <numbers>

#include "grainflow/common/config.h"
#include "grainflow/common/error.h"
#include "grainflow/common/h5.h"
#include "grainflow/sph/run.h"
#include "grainflow/sph/scenario.h"

namespace grainflow::compare {

SimulationSeries open_simulation(const std::filesystem::path& path,
                                 std::optional<PlaneSection> section) {
  SimulationSeries sim;
  sim.name = path.string();
  std::string config_toml, scenario_folder;
  {
    h5::File file = h5::open_grainflow_file(path, "sph", nullptr, sph::kResultFormatVersion);
    // The length of /snapshots/time is the number of finished snapshots.
    if (!h5::exists(file.id(), "/snapshots/time")) {
      throw InputError(path.string() + ": holds no snapshot");
    }
    sim.times = h5::read_dataset<double>(file.id(), "/snapshots/time").data;
    if (sim.times.empty())
      throw InputError(path.string() + ": holds no snapshot");
    config_toml = h5::read_string_attribute(file.id(), "config");
    if (h5::has_attribute(file.id(), "scenario_folder"))
      scenario_folder = h5::read_string_attribute(file.id(), "scenario_folder");
  }
  // The walls and h come from the scenario the run was made with; its relative paths (a
  // mesh wall's STL file) from the folder of its scenario file.
  const std::filesystem::path source =
      scenario_folder.empty() ? path : std::filesystem::path(scenario_folder) / path.filename();
  const auto config =
      config::Config::resolve_text(sph::scenario_schema(), config_toml, source.string());
  const auto scenario = std::make_shared<const sph::Scenario>(sph::build_scenario(config));
  sim.smoothing_length = scenario->setup.params.h_factor * scenario->setup.params.spacing;
  // An axisymmetric run is seen as its r–z plane mirrored about the axis: the section
  // through the axis, the whole width of a column or silo, as a camera sees a body cut
  // in half behind glass. Each particle's volume is then its area in that plane,
  // M/(2π r ρ); a mirrored particle has the id −(id + 1) (unique, stable for the
  // interpolation by id); the axis itself is no wall there.
  const bool mirrored = scenario->setup.params.geometry == sph::Geometry::axisymmetric;
  const bool three_d = scenario->setup.params.geometry == sph::Geometry::three_d;
  if (three_d && !section)
    throw InputError(path.string() + ": a 3-D run, seen on a plane section only: "
                                     "--sph.section z=POSITION,HALF_THICKNESS [m]");
  if (section && !three_d)
    throw ConfigError("sph.section: " + path.string() + " is a 2-D run, it has no section");
  if (section && section->axis != 2)
    throw ConfigError("sph.section: a grainflow 3-D run is seen in its x-y plane (y up): "
                      "cut it along z");
  const double section_z = section ? section->position : 0.0;
  sim.walls = [scenario, mirrored, section_z](double t) {
    WallLines lines;
    // A 3-D run's walls are their traces on the section's plane.
    const sph::Domain& dom = scenario->setup.domain;
    const sph::Box3 box{{dom.x_min, dom.y_min, dom.z_min}, {dom.x_max, dom.y_max, dom.z_max}};
    for (const sph::Wall3& wall : scenario->setup.walls_3d) {
      if (t >= wall.removed_at)
        continue;
      for (const auto& trace :
           sph::section_traces(wall, sph::wall_displacement(wall.motion, t), section_z, box)) {
        std::vector<std::array<double, 2>> line;
        for (const Eigen::Vector2d& q : trace)
          line.push_back({q.x(), q.y()});
        lines.push_back(std::move(line));
      }
    }
    for (const sph::Wall& wall : scenario->setup.walls) {
      if (t >= wall.removed_at)  // a gate that has opened
        continue;
      const Eigen::Vector2d d = sph::wall_displacement(wall.motion, t);
      bool on_axis = true;
      std::vector<std::array<double, 2>> line;
      for (const Eigen::Vector2d& p : wall.points) {
        line.push_back({p.x() + d.x(), p.y() + d.y()});
        on_axis = on_axis && p.x() + d.x() == 0.0;
      }
      if (mirrored && on_axis)
        continue;
      if (mirrored) {
        // The mirror image, reversed so that the material stays on its left.
        std::vector<std::array<double, 2>> image(line.rbegin(), line.rend());
        for (auto& q : image)
          q[0] = -q[0];
        lines.push_back(std::move(image));
      }
      lines.push_back(std::move(line));
    }
    return lines;
  };
  sim.load = [path, mirrored, section](std::size_t k) {
    sph::Snapshot snapshot = sph::read_snapshot(path, static_cast<std::int64_t>(k));
    sph::Particles& p = snapshot.particles;
    if (section) {
      std::vector<std::uint8_t> keep(p.size());
      for (std::size_t i = 0; i < p.size(); ++i)
        keep[i] = std::abs(p.z[i] - section->position) <= section->half_thickness;
      p.compact(keep);
      if (p.size() == 0)
        throw InputError(path.string() + ": no particle lies in sph.section at snapshot " +
                         std::to_string(k));
      // From here on a volume is an area in the plane.
      for (std::size_t i = 0; i < p.size(); ++i)
        p.mass[i] /= 2.0 * section->half_thickness;
    }
    ParticleSnapshot s;
    s.time = snapshot.time;
    s.id = p.id;
    s.x = p.x;
    s.y = p.y;
    s.vx = p.vx;
    s.vy = p.vy;
    s.volume.resize(p.size());
    for (std::size_t i = 0; i < p.size(); ++i)
      s.volume[i] = mirrored ? p.mass[i] / (2.0 * std::numbers::pi * std::abs(p.x[i]) * p.density[i])
                             : p.mass[i] / p.density[i];
    if (mirrored) {
      const std::size_t n = p.size();
      for (std::size_t i = 0; i < n; ++i) {
        s.id.push_back(-(p.id[i] + 1));
        s.x.push_back(-p.x[i]);
        s.y.push_back(p.y[i]);
        s.vx.push_back(-p.vx[i]);
        s.vy.push_back(p.vy[i]);
        s.volume.push_back(s.volume[i]);
      }
    }
    return s;
  };
  return sim;
}

}  // namespace grainflow::compare
