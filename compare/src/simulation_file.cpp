#include "grainflow/compare/simulation_file.h"

#include <memory>

#include "grainflow/common/config.h"
#include "grainflow/common/error.h"
#include "grainflow/common/h5.h"
#include "grainflow/sph/run.h"
#include "grainflow/sph/scenario.h"

namespace grainflow::compare {

SimulationSeries open_simulation(const std::filesystem::path& path) {
  SimulationSeries sim;
  sim.name = path.string();
  std::string config_toml;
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
  }
  // The walls and h come from the scenario the run was made with.
  const auto config = config::Config::resolve_text(sph::scenario_schema(), config_toml, sim.name);
  const auto scenario = std::make_shared<const sph::Scenario>(sph::build_scenario(config));
  sim.smoothing_length = scenario->setup.params.h_factor * scenario->setup.params.spacing;
  sim.walls = [scenario](double t) {
    WallLines lines;
    for (const sph::Wall& wall : scenario->setup.walls) {
      const Eigen::Vector2d d = sph::wall_displacement(wall.motion, t);
      std::vector<std::array<double, 2>> line;
      for (const Eigen::Vector2d& p : wall.points)
        line.push_back({p.x() + d.x(), p.y() + d.y()});
      lines.push_back(std::move(line));
    }
    return lines;
  };
  sim.load = [path](std::size_t k) {
    const sph::Snapshot snapshot = sph::read_snapshot(path, static_cast<std::int64_t>(k));
    const sph::Particles& p = snapshot.particles;
    ParticleSnapshot s;
    s.time = snapshot.time;
    s.id = p.id;
    s.x = p.x;
    s.y = p.y;
    s.vx = p.vx;
    s.vy = p.vy;
    s.volume.resize(p.size());
    for (std::size_t i = 0; i < p.size(); ++i)
      s.volume[i] = p.mass[i] / p.density[i];
    return s;
  };
  return sim;
}

}  // namespace grainflow::compare
