#include "grainflow/sph/run.h"

#ifdef _OPENMP
#include <omp.h>
#endif

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "grainflow/common/error.h"
#include "grainflow/common/h5.h"
#include "grainflow/common/interrupt.h"
#include "grainflow/common/log.h"
#include "grainflow/common/progress.h"
#include "grainflow/common/xdmf.h"

namespace grainflow::sph {

namespace {

std::string snapshot_group(std::size_t index) {
  char name[32];
  std::snprintf(name, sizeof name, "/snapshots/%06zu", index);
  return name;
}

struct Field {
  const char* name;
  const std::vector<double>* data;
  const char* units;
  const char* long_name;
};

std::vector<Field> fields(const Particles& p) {
  return {{"x", &p.x, "m", "horizontal position"},
          {"y", &p.y, "m", "vertical position"},
          {"vx", &p.vx, "m/s", "horizontal velocity"},
          {"vy", &p.vy, "m/s", "vertical velocity"},
          {"ax", &p.ax, "m/s^2", "horizontal acceleration of the last step"},
          {"ay", &p.ay, "m/s^2", "vertical acceleration of the last step"},
          {"mass", &p.mass, "kg/m", "mass per metre of depth"},
          {"density", &p.density, "kg/m^3", "density"},
          {"sxx", &p.sxx, "Pa", "Cauchy stress xx (tension positive)"},
          {"syy", &p.syy, "Pa", "Cauchy stress yy (tension positive)"},
          {"sxy", &p.sxy, "Pa", "Cauchy stress xy"},
          {"szz", &p.szz, "Pa", "Cauchy stress zz (out of plane)"},
          {"plastic_strain", &p.plastic_strain, "-", "accumulated equivalent plastic strain"},
          {"volumetric_strain", &p.volumetric_strain, "-", "volumetric strain"},
          {"volumetric_strain_min", &p.volumetric_strain_min, "-",
           "most compressive volumetric strain reached"}};
}

class ResultWriter {
 public:
  ResultWriter(const RunOptions& o, const Scenario& s, const config::Config& c)
      : file_(o.output, h5::File::Mode::create), xmf_(o.output) {
    xmf_.replace_extension(".xmf");
    file_.write_header("sph", kResultFormatVersion, c.to_toml());
    h5::write_attribute(file_.id(), "complete", std::int64_t{0});
    h5::create_group(file_.id(), "/snapshots");
    steps_.emplace(file_.id(), "/snapshots/step", std::vector<hsize_t>{},
                   h5::Meta{"-", "step number of each snapshot"});
    counts_.emplace(file_.id(), "/snapshots/particles", std::vector<hsize_t>{},
                    h5::Meta{"-", "particles in each snapshot"});
    times_.emplace(file_.id(), "/snapshots/time", std::vector<hsize_t>{},
                   h5::Meta{"s", "simulated time of each snapshot"});
    h5::write_attribute(file_.id(), "scenario_type", s.type);
    h5::write_attribute(file_.id(), "spacing", s.setup.params.spacing);
    h5::write_attribute(file_.id(), "stiffness_scale", s.stiffness_scale);
    for (std::size_t w = 0; w < s.setup.walls.size(); ++w) {
      const Wall& wall = s.setup.walls[w];
      std::vector<double> xy;
      for (const auto& q : wall.points) {
        xy.push_back(q.x());
        xy.push_back(q.y());
      }
      const std::string path = "/walls/" + std::to_string(w) + "/points";
      h5::create_group(file_.id(), "/walls/" + std::to_string(w));
      h5::write_dataset(file_.id(), path, xy.data(), {wall.points.size(), 2},
                        {"m", "wall polyline at rest (material on its left)"});
      h5::Handle g = h5::open_group(file_.id(), "/walls/" + std::to_string(w));
      h5::write_attribute(g.get(), "name", wall.name);
      h5::write_attribute(g.get(), "friction", wall.friction);
    }
    file_.flush();
  }

  void write(const Solver& solver) {
    const Particles& p = solver.particles();
    const std::string group = snapshot_group(count_);
    h5::Handle g = h5::create_group(file_.id(), group);
    const hsize_t n = p.size();
    for (const Field& f : fields(p))
      h5::write_dataset(file_.id(), group + "/" + f.name, f.data->data(), {n},
                        {f.units, f.long_name});
    h5::write_dataset(file_.id(), group + "/material", p.material.data(), {n},
                      {"-", "material index"});
    h5::write_dataset(file_.id(), group + "/id", p.id.data(), {n}, {"-", "particle id"});
    const std::vector<float> zeros(p.size(), 0.0f);
    h5::write_dataset(file_.id(), group + "/zeros", zeros.data(), {n},
                      {"-", "zero z component for 3-component vectors in XDMF"});
    h5::write_attribute(g.get(), "time", solver.time());
    h5::write_attribute(g.get(), "step", solver.step_count());
    h5::write_attribute(g.get(), "dt", solver.last_dt());
    h5::write_attribute(g.get(), "discharged_mass", solver.discharged_mass());
    const std::int64_t step = solver.step_count(), particles = static_cast<std::int64_t>(n);
    const double time = solver.time();
    steps_->append(&step);
    counts_->append(&particles);
    times_->append(&time);  // last: its length counts the finished snapshots
    ++count_;
    file_.flush();

    xdmf::Grid grid;
    grid.topology = xdmf::Grid::Topology::polyvertex;
    grid.time = solver.time();
    grid.nx = n;
    auto ref = [&](const std::string& name, const char* type = "Float", int precision = 8) {
      xdmf::DataRef r;
      r.dataset = group + "/" + name;
      r.dims = {n};
      r.number_type = type;
      r.precision = precision;
      return r;
    };
    grid.x = ref("x");
    grid.y = ref("y");
    xdmf::Attribute velocity{"velocity",
                             xdmf::Attribute::Type::vector,
                             xdmf::Attribute::Center::node,
                             {ref("vx"), ref("vy"), ref("zeros", "Float", 4)}};
    grid.attributes.push_back(velocity);
    for (const char* name : {"density", "sxx", "syy", "sxy", "plastic_strain"})
      grid.attributes.push_back(
          {name, xdmf::Attribute::Type::scalar, xdmf::Attribute::Center::node, {ref(name)}});
    grid.attributes.push_back({"material",
                               xdmf::Attribute::Type::scalar,
                               xdmf::Attribute::Center::node,
                               {ref("material", "Int", 4)}});
    grids_.push_back(grid);
    xdmf::write_time_series(xmf_, file_.path().filename().string(), grids_);
  }

  std::size_t count() const { return count_; }
  void mark_complete() {
    h5::write_attribute(file_.id(), "complete", std::int64_t{1});
    file_.flush();
  }

 private:
  h5::File file_;
  std::optional<h5::Stack<std::int64_t>> steps_, counts_;
  std::optional<h5::Stack<double>> times_;
  std::filesystem::path xmf_;
  std::vector<xdmf::Grid> grids_;
  std::size_t count_ = 0;
};

struct SeriesRow {
  double runout = 0.0, height = 0.0, gauge_mass = 0.0, gauge_fall = 0.0;
};

SeriesRow measure(const Solver& solver, const Gauge& gauge) {
  SeriesRow r;
  const Particles& p = solver.particles();
  const double half = 0.5 * solver.setup().params.spacing;
  r.runout = -1e300;
  r.height = -1e300;
  for (std::size_t i = 0; i < p.size(); ++i) {
    r.runout = std::max(r.runout, p.x[i] + half);
    r.height = std::max(r.height, p.y[i] + half);
    if (gauge.active && p.x[i] > gauge.x_min && p.x[i] < gauge.x_max && p.y[i] > gauge.y_min &&
        p.y[i] < gauge.y_max) {
      r.gauge_mass += p.mass[i];
      r.gauge_fall = std::max(r.gauge_fall, -p.vy[i]);
    }
  }
  if (p.size() == 0)
    r.runout = r.height = 0.0;
  return r;
}

// The value of a key as TOML text, or "(unset)".
std::string value_text(const config::Config& c, const config::Key& key) {
  if (!c.has(key.name))
    return "(unset)";
  switch (key.kind) {
    case config::Kind::boolean:
      return config::to_toml_value(c.boolean(key.name));
    case config::Kind::integer:
      return config::to_toml_value(c.integer(key.name));
    case config::Kind::real:
      return config::to_toml_value(c.real(key.name));
    case config::Kind::string:
      return config::to_toml_value(c.string(key.name));
    case config::Kind::real_list:
      return config::to_toml_value(c.reals(key.name));
    case config::Kind::string_list:
      return config::to_toml_value(c.strings(key.name));
  }
  return {};
}

void check_same_scenario(const config::Config& c, const std::string& stored_toml,
                         const std::filesystem::path& file) {
  config::Config stored;
  try {
    stored = config::Config::resolve_text(c.schema(), stored_toml, file.string());
  } catch (const ConfigError& e) {
    c.fail("restart.file", std::string("its configuration does not resolve: ") + e.what());
  }
  for (const config::Key& key : c.schema().keys()) {
    if (!is_physics_key(key.name))
      continue;
    const std::string now = value_text(c, key), then = value_text(stored, key);
    if (now != then)
      c.fail("restart.file", file.string() + " is a snapshot of another scenario: " + key.name +
                                 " = " + then + " there, " + now + " here");
  }
}

}  // namespace

RunOptions run_options(const config::Config& c) {
  RunOptions o;
  o.output = c.string("output.file");
  o.series = c.string("output.series");
  if (o.series.empty()) {
    o.series = o.output;
    o.series.replace_extension(".csv");
  }
  o.snapshot_every = c.integer("output.snapshot_every");
  o.snapshot_interval = c.real("output.snapshot_interval");
  o.series_every = c.integer("output.series_every");
  if (c.has("restart.file"))
    o.restart_file = c.string("restart.file");
  o.restart_snapshot = c.integer("restart.snapshot");
  o.threads = static_cast<int>(c.integer("solver.threads"));
  return o;
}

Snapshot read_snapshot(const std::filesystem::path& path, std::int64_t index) {
  h5::File file = h5::open_grainflow_file(path, "sph");
  Snapshot s;
  if (!h5::exists(file.id(), "/snapshots/time"))
    throw InputError(path.string() + ": holds no snapshot");
  const auto time_dims = h5::dataset_dims(file.id(), "/snapshots/time");
  s.count = time_dims.size() == 1 ? static_cast<std::size_t>(time_dims[0]) : 0;
  if (s.count == 0)
    throw InputError(path.string() + ": holds no snapshot");
  const std::int64_t last = static_cast<std::int64_t>(s.count) - 1;
  if (index < 0)
    index = last;
  if (index > last)
    throw InputError(path.string() + ": snapshot " + std::to_string(index) +
                     " requested, the file holds 0.." + std::to_string(last));
  s.config_toml = h5::read_string_attribute(file.id(), "config");
  const std::string group = snapshot_group(static_cast<std::size_t>(index));
  h5::Handle g = h5::open_group(file.id(), group);
  s.time = h5::read_real_attribute(g.get(), "time");
  s.step = h5::read_integer_attribute(g.get(), "step");
  s.discharged_mass = h5::read_real_attribute(g.get(), "discharged_mass");
  Particles& p = s.particles;
  auto x = h5::read_dataset<double>(file.id(), group + "/x");
  p.resize(x.size());
  for (const Field& f : fields(p)) {
    auto a = h5::read_dataset<double>(file.id(), group + "/" + f.name);
    if (a.size() != p.size())
      throw InputError(path.string() + ": " + group + " is inconsistent");
    *const_cast<std::vector<double>*>(f.data) = std::move(a.data);
  }
  p.material = h5::read_dataset<std::int32_t>(file.id(), group + "/material").data;
  p.id = h5::read_dataset<std::int64_t>(file.id(), group + "/id").data;
  if (p.material.size() != p.size() || p.id.size() != p.size())
    throw InputError(path.string() + ": " + group + " is inconsistent");
  return s;
}

RunSummary run_simulation(const Scenario& scenario, const config::Config& config,
                          const RunOptions& o) {
#ifdef _OPENMP
  if (o.threads > 0)
    omp_set_num_threads(o.threads);
#endif
  std::optional<Solver> solver;
  if (o.restart_file) {
    Snapshot snap = read_snapshot(*o.restart_file, o.restart_snapshot);
    check_same_scenario(config, snap.config_toml, *o.restart_file);
    for (std::int32_t m : snap.particles.material)
      if (m < 0 || static_cast<std::size_t>(m) >= scenario.setup.materials.size())
        throw InputError(o.restart_file->string() + ": a particle has an unknown material");
    log::info("restarting from ", o.restart_file->string(), " at t = ", snap.time, " s (step ",
              snap.step, ")");
    solver.emplace(scenario.setup, std::move(snap.particles), snap.time, snap.step,
                   snap.discharged_mass, true);
  } else {
    solver.emplace(scenario.setup, scenario.particles);
  }
  ResultWriter writer(o, scenario, config);
  std::ofstream csv(o.series);
  if (!csv)
    throw OutputError("cannot write the time series " + o.series.string());
  csv << "time [s],dt [s],kinetic_energy [J/m],discharged_mass [kg/m],runout [m],height [m],"
         "particles [-],gauge_fill [-],gauge_max_fall_speed [m/s]\n";
  csv.precision(10);
  RunSummary summary;
  auto write_row = [&] {
    const SeriesRow r = measure(*solver, scenario.gauge);
    const double fill = scenario.gauge.active ? r.gauge_mass / scenario.gauge.capacity_mass : 0.0;
    summary.gauge_fill_ratio = fill;
    summary.max_gauge_fall_speed = std::max(summary.max_gauge_fall_speed, r.gauge_fall);
    csv << solver->time() << ',' << solver->last_dt() << ',' << solver->kinetic_energy() << ','
        << solver->discharged_mass() << ',' << r.runout << ',' << r.height << ','
        << solver->particles().size() << ',' << fill << ',' << r.gauge_fall << '\n';
    csv.flush();
  };
  writer.write(*solver);
  write_row();
  const double interval = o.snapshot_interval;
  double next_time =
      interval > 0.0 ? (std::floor(solver->time() / interval + 1e-9) + 1.0) * interval : 0.0;
  const auto total = static_cast<std::int64_t>(std::llround(scenario.end_time * 1e6));
  std::optional<Progress> progress;
  if (o.progress)
    progress.emplace("simulate", total, "us simulated");
  std::int64_t last_snapshot_step = solver->step_count();
  const auto started = std::chrono::steady_clock::now();
  while (solver->time() < scenario.end_time) {
    try {
      solver->step();
    } catch (const std::runtime_error& e) {
      writer.write(*solver);
      throw InputError(std::string("the simulation failed: ") + e.what() +
                       "; the state was written as the last snapshot");
    }
    const std::int64_t step = solver->step_count();
    bool snap = o.snapshot_every > 0 && step % o.snapshot_every == 0;
    if (interval > 0.0 && solver->time() >= next_time - 1e-12 * interval) {
      snap = true;
      while (next_time <= solver->time() + 1e-12 * interval)
        next_time += interval;
    }
    if (snap) {
      writer.write(*solver);
      last_snapshot_step = step;
    }
    if (step % o.series_every == 0)
      write_row();
    if (step % 50 == 0) {
      std::ostringstream detail;
      detail << "t = " << solver->time() << " s, dt = " << solver->last_dt() << " s, "
             << solver->particles().size() << " particles";
      if (progress)
        progress->update(std::min(total, static_cast<std::int64_t>(solver->time() * 1e6)),
                         detail.str());
    }
    if (interrupt_requested()) {
      if (last_snapshot_step != step)
        writer.write(*solver);
      throw Interrupted("interrupted at t = " + std::to_string(solver->time()) +
                        " s; the state was written as snapshot " +
                        std::to_string(writer.count() - 1) + " of " + o.output.string());
    }
  }
  if (last_snapshot_step != solver->step_count())
    writer.write(*solver);
  write_row();
  writer.mark_complete();
  if (progress) {
    progress->update(total);
    progress->finish();
  }
  summary.time = solver->time();
  summary.steps = solver->step_count();
  summary.snapshots = writer.count();
  summary.particles = solver->particles().size();
  summary.discharged_mass = solver->discharged_mass();
  summary.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  summary.wall_corrections = solver->wall_corrections();
  return summary;
}

}  // namespace grainflow::sph
