#include "grainflow/compare/external_simulation.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "grainflow/common/error.h"
#include "text_table.h"
#include "vtk_xml.h"

namespace fs = std::filesystem;

namespace grainflow::compare {
namespace {

// grainflow's own default h = 1.2 dp (sph/solver.h), for runs that give only dp.
constexpr double kDefaultHFactor = 1.2;

// One snapshot as read, in the solver's axes and SI units.
struct RawParticles {
  std::array<std::vector<double>, 3> position;  // z empty for a 2-D file
  std::array<std::vector<double>, 3> velocity;
  std::vector<std::int64_t> id;  // empty without ids
  std::vector<double> volume;    // empty without volumes
  std::size_t size() const { return position[0].size(); }
};

std::string list_names(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names)
    out += (out.empty() ? "" : ", ") + n;
  return out.empty() ? "nothing" : out;
}

double unit_factor(const std::string& unit, bool velocity, const std::string& where) {
  if (unit.empty() || unit == (velocity ? "m/s" : "m"))
    return 1.0;
  if (unit == (velocity ? "mm/s" : "mm"))
    return 1e-3;
  throw InputError(where + " is in '" + unit + "', not " + (velocity ? "m/s or mm/s" : "m or mm"));
}

RawParticles read_csv_particles(const fs::path& path, double* time) {
  const detail::Table t = detail::read_table(path);
  const std::string file = path.string();
  RawParticles p;
  const char* axes[3] = {"x", "y", "z"};
  const std::initializer_list<std::string_view> vel_names[3] = {
      {"vx", "u"}, {"vy", "v"}, {"vz", "w"}};
  for (int a = 0; a < 3; ++a) {
    const int c = t.find({axes[a]});
    if (c < 0) {
      if (a < 2)
        throw InputError(file + ": no '" + axes[a] +
                         "' column (the header names: " + list_names(t.names) + ")");
      continue;
    }
    const double f = unit_factor(t.units[c], false, file + ": column " + axes[a]);
    for (const double v : t.columns[c])
      p.position[a].push_back(v * f);
  }
  for (int a = 0; a < 3; ++a) {
    const int c = t.find(vel_names[a]);
    if (c < 0) {
      if (a < 2 || !p.position[2].empty())
        throw InputError(file + ": no velocity column '" + std::string(*vel_names[a].begin()) +
                         "' (the header names: " + list_names(t.names) + ")");
      continue;
    }
    const double f = unit_factor(t.units[c], true, file + ": column " + t.names[c]);
    for (const double v : t.columns[c])
      p.velocity[a].push_back(v * f);
  }
  if (const int c = t.find({"id", "idp", "ids", "particle_id"}); c >= 0) {
    for (const double v : t.columns[c])
      p.id.push_back(static_cast<std::int64_t>(std::llround(v)));
  }
  const int vol = t.find({"volume", "vol"});
  const int mass = t.find({"mass", "m"});
  const int rho = t.find({"density", "rho", "rhop"});
  if (vol >= 0) {
    p.volume = t.columns[vol];
  } else if (mass >= 0 && rho >= 0) {
    for (std::size_t i = 0; i < t.rows(); ++i)
      p.volume.push_back(t.columns[mass][i] / t.columns[rho][i]);
  }
  if (time) {
    const int tc = t.find({"time", "t"});
    *time = tc >= 0 && t.rows() > 0 ? t.columns[tc][0] : std::nan("");
  }
  return p;
}

const detail::VtkArray* find_array(const detail::VtkPoints& v,
                                   std::initializer_list<std::string_view> names) {
  for (const std::string_view n : names) {
    for (const auto& [name, array] : v.arrays) {
      if (detail::lower(name) == n)
        return &array;
    }
  }
  return nullptr;
}

RawParticles read_vtk_particles(const fs::path& path) {
  const detail::VtkPoints v = detail::read_vtk_points(path);
  const std::string file = path.string();
  const std::size_t n = v.size();
  RawParticles p;
  for (int a = 0; a < 3; ++a) {
    p.position[a].resize(n);
    for (std::size_t i = 0; i < n; ++i)
      p.position[a][i] = v.points[3 * i + a];
  }
  if (const detail::VtkArray* vel = find_array(v, {"vel", "velocity", "v", "u"})) {
    for (int a = 0; a < std::min(3, vel->components); ++a) {
      p.velocity[a].resize(n);
      for (std::size_t i = 0; i < n; ++i)
        p.velocity[a][i] = vel->values[i * vel->components + a];
    }
  } else {
    const std::initializer_list<std::string_view> names[3] = {
        {"vx", "u"}, {"vy", "v"}, {"vz", "w"}};
    for (int a = 0; a < 3; ++a) {
      if (const detail::VtkArray* c = find_array(v, names[a]); c && c->components == 1)
        p.velocity[a] = c->values;
    }
  }
  if (p.velocity[0].empty() || p.velocity[1].empty()) {
    std::vector<std::string> names;
    for (const auto& [name, array] : v.arrays)
      names.push_back(name);
    throw InputError(file +
                     ": no velocity point data (an array named Vel or Velocity, or vx, vy); "
                     "the file holds " +
                     list_names(names));
  }
  if (const detail::VtkArray* id = find_array(v, {"id", "idp", "ids", "particle_id"});
      id && id->components == 1) {
    for (const double x : id->values)
      p.id.push_back(static_cast<std::int64_t>(std::llround(x)));
  }
  const detail::VtkArray* vol = find_array(v, {"volume", "vol", "volumetricmeasure"});
  const detail::VtkArray* mass = find_array(v, {"mass"});
  const detail::VtkArray* rho = find_array(v, {"density", "rho", "rhop"});
  if (vol && vol->components == 1) {
    p.volume = vol->values;
  } else if (mass && rho && mass->components == 1 && rho->components == 1) {
    for (std::size_t i = 0; i < n; ++i)
      p.volume.push_back(mass->values[i] / rho->values[i]);
  }
  return p;
}

bool is_vtk(const fs::path& f) {
  const std::string e = detail::lower(f.extension().string());
  return e == ".vtp" || e == ".vtu";
}

// One snapshot: the files of one time (a .pvd may list parts), read and joined.
RawParticles read_snapshot(const std::vector<fs::path>& files) {
  RawParticles all;
  for (const fs::path& f : files) {
    if (!fs::exists(f))
      throw InputError(f.string() + ": no such file");
    RawParticles p = is_vtk(f) ? read_vtk_particles(f) : read_csv_particles(f, nullptr);
    const std::size_t before = all.size();
    if (before > 0 && (p.id.empty() != all.id.empty() || p.volume.empty() != all.volume.empty()))
      throw InputError(f.string() + ": its columns differ from the other parts of the snapshot");
    for (int a = 0; a < 3; ++a) {
      all.position[a].insert(all.position[a].end(), p.position[a].begin(), p.position[a].end());
      all.velocity[a].insert(all.velocity[a].end(), p.velocity[a].begin(), p.velocity[a].end());
    }
    all.id.insert(all.id.end(), p.id.begin(), p.id.end());
    all.volume.insert(all.volume.end(), p.volume.begin(), p.volume.end());
  }
  return all;
}

}  // namespace

PlaneSection parse_section(std::string_view text) {
  const std::string s(text);
  const auto fail = [&] {
    return ConfigError("sph.section = '" + s +
                       "': expected axis=position,half_thickness in m, "
                       "e.g. z=0.01,0.002");
  };
  if (s.size() < 3 || s[1] != '=' || (s[0] != 'x' && s[0] != 'y' && s[0] != 'z'))
    throw fail();
  PlaneSection section;
  section.axis = s[0] - 'x';
  const char* p = s.c_str() + 2;
  char* end = nullptr;
  section.position = std::strtod(p, &end);
  if (end == p || *end != ',')
    throw fail();
  p = end + 1;
  section.half_thickness = std::strtod(p, &end);
  if (end == p || *end != '\0' || !std::isfinite(section.position))
    throw fail();
  if (!(section.half_thickness > 0) || !std::isfinite(section.half_thickness))
    throw ConfigError("sph.section = '" + s + "': the half thickness must be positive");
  return section;
}

SimulationSeries open_external_simulation(const std::string& input,
                                          const ExternalSimulationParams& params) {
  // The snapshots: their files and times.
  std::vector<std::vector<fs::path>> snapshots;
  std::vector<double> times;
  const std::string ext = detail::lower(fs::path(input).extension().string());
  if (ext == ".pvd") {
    if (!params.times.empty() || params.interval)
      throw ConfigError(input +
                        ": a .pvd gives the snapshot times; leave out sph.times and sph.interval");
    if (!fs::exists(input))
      throw InputError(input + ": no such file");
    for (const detail::PvdEntry& e : detail::read_pvd(input)) {
      if (!fs::exists(e.file))
        throw InputError(input + ": names '" + e.file.string() + "', which does not exist");
      if (!times.empty() && e.time == times.back()) {
        snapshots.back().push_back(e.file);
      } else {
        times.push_back(e.time);
        snapshots.push_back({e.file});
      }
    }
  } else {
    const std::vector<fs::path> files = detail::expand_file_series(input);
    for (const auto& f : files)
      snapshots.push_back({f});
    if (!params.times.empty()) {
      if (params.times.size() != files.size()) {
        throw ConfigError("sph.times holds " + std::to_string(params.times.size()) +
                          " times for the " + std::to_string(files.size()) + " files of '" + input +
                          "'");
      }
      times = params.times;
    } else if (params.interval) {
      for (std::size_t k = 0; k < files.size(); ++k)
        times.push_back(params.start_time + static_cast<double>(k) * *params.interval);
    } else if (!is_vtk(files[0])) {
      // Each CSV file's own time column.
      for (const auto& f : files) {
        double t = 0;
        read_csv_particles(f, &t);
        if (!std::isfinite(t)) {
          throw ConfigError(f.string() +
                            ": no time column; give the snapshot times (--sph.times "
                            "t0,t1,.. one per file, or --sph.interval and --sph.start_time)");
        }
        times.push_back(t);
      }
    } else {
      throw ConfigError(input +
                        ": give the snapshot times (--sph.times t0,t1,.. one per file, or "
                        "--sph.interval and --sph.start_time), or a .pvd that lists them");
    }
    for (std::size_t k = 1; k < times.size(); ++k) {
      if (!(times[k] > times[k - 1]))
        throw InputError(input + ": the snapshot times must increase (" +
                         std::to_string(times[k - 1]) + " s, then " + std::to_string(times[k]) +
                         " s, at " + snapshots[k][0].string() + ")");
    }
  }

  const std::array<int, 2> plane = params.plane;
  if (params.section && (params.section->axis == plane[0] || params.section->axis == plane[1]))
    throw ConfigError("sph.section cuts along an axis of the camera plane (sph.plane)");
  const int third = 3 - plane[0] - plane[1];

  // The first snapshot decides whether particles carry ids and volumes.
  const RawParticles first = read_snapshot(snapshots[0]);
  const std::string first_name = snapshots[0][0].string();
  if (first.size() == 0)
    throw InputError(first_name + ": holds no particle");
  if (!params.section && !first.position[third].empty()) {
    const auto [lo, hi] =
        std::minmax_element(first.position[third].begin(), first.position[third].end());
    if (*hi - *lo > 1e-9 * std::max(1.0, std::abs(*hi))) {
      std::ostringstream m;
      m << first_name << ": a 3-D snapshot ("
        << "xyz"[third] << " from " << *lo << " to " << *hi
        << " m); compare it on a section: --sph.section "
        << "xyz"[third] << "=position,half_thickness";
      throw InputError(m.str());
    }
  }
  if (params.section && first.position[params.section->axis].empty())
    throw InputError(first_name + ": a 2-D snapshot (no " +
                     std::string(1, "xyz"[params.section->axis]) +
                     " coordinate) cannot be cut by sph.section");
  const bool volumes = !first.volume.empty();
  if (!volumes && !params.spacing) {
    throw ConfigError(first_name +
                      ": no particle volumes (a volume column, or mass and density): "
                      "give the particle spacing (--sph.spacing, m)");
  }
  if (!params.smoothing_length && !params.spacing) {
    throw ConfigError(input +
                      ": give the kernel h of the resampling (--resample.smoothing_length, m) "
                      "or the particle spacing (--sph.spacing, m; h = 1.2 spacing)");
  }

  SimulationSeries sim;
  sim.name = input;
  sim.times = times;
  sim.smoothing_length =
      params.smoothing_length.value_or(kDefaultHFactor * params.spacing.value_or(0));
  sim.stable_ids = !first.id.empty();
  sim.walls = [](double) { return WallLines{}; };
  sim.load = [snapshots, times, params, plane, volumes, ids = sim.stable_ids](std::size_t k) {
    const RawParticles raw = read_snapshot(snapshots.at(k));
    const std::string name = snapshots[k][0].string();
    if (raw.volume.empty() == volumes || raw.id.empty() == ids)
      throw InputError(name + ": its columns differ from the first snapshot's (ids, volumes)");
    for (const int a : plane) {
      if (raw.position[a].empty() || raw.velocity[a].empty())
        throw InputError(name + ": no " + std::string(1, "xyz"[a]) +
                         " position or velocity for the camera plane");
    }
    const double dp = params.spacing.value_or(0);
    ParticleSnapshot s;
    s.time = times[k];
    for (std::size_t i = 0; i < raw.size(); ++i) {
      double area = volumes ? raw.volume[i] : dp * dp;
      if (params.section) {
        const double off = raw.position[params.section->axis][i] - params.section->position;
        if (std::abs(off) > params.section->half_thickness)
          continue;
        area = (volumes ? raw.volume[i] : dp * dp * dp) / (2 * params.section->half_thickness);
      }
      s.id.push_back(ids ? raw.id[i] : static_cast<std::int64_t>(s.x.size()));
      s.x.push_back(raw.position[plane[0]][i]);
      s.y.push_back(raw.position[plane[1]][i]);
      s.vx.push_back(raw.velocity[plane[0]][i]);
      s.vy.push_back(raw.velocity[plane[1]][i]);
      s.volume.push_back(area);
    }
    if (s.size() == 0)
      throw InputError(name + ": no particle lies in sph.section");
    if (ids) {
      // Interpolation in time matches particles by id: two with one id would be mixed up.
      std::vector<std::int64_t> sorted = s.id;
      std::sort(sorted.begin(), sorted.end());
      const auto twice = std::adjacent_find(sorted.begin(), sorted.end());
      if (twice != sorted.end())
        throw InputError(name + ": particle id " + std::to_string(*twice) + " appears twice");
    }
    return s;
  };
  return sim;
}

}  // namespace grainflow::compare
