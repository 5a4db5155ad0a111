#include "grainflow/sph/run.h"

#ifdef _OPENMP
#include <omp.h>
#endif

#include <algorithm>
#include <optional>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <utility>
#include <vector>

#include "grainflow/common/atomic_file.h"
#include "grainflow/common/error.h"
#include "grainflow/common/h5.h"
#include "grainflow/common/interrupt.h"
#include "grainflow/common/log.h"
#include "grainflow/common/progress.h"
#include "grainflow/common/xdmf.h"
#include "grainflow/sph/solver3d.h"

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

// The units of the extensive quantities: per metre of depth in plane strain, the whole
// body's in axisymmetry (the particles' masses are their rings') and in 3-D.
struct Units {
  const char *mass, *energy, *force;
};

Units units(Geometry g) {
  if (g != Geometry::plane_strain)
    return {"kg", "J", "N"};
  return {"kg/m", "J/m", "N/m"};
}

std::vector<Field> fields(const Particles& p, Geometry g = Geometry::plane_strain) {
  const bool ring = g == Geometry::axisymmetric;
  std::vector<Field> f{{"x", &p.x, "m", "horizontal position"},
          {"y", &p.y, "m", "vertical position"},
          {"vx", &p.vx, "m/s", "horizontal velocity"},
          {"vy", &p.vy, "m/s", "vertical velocity"},
          {"ax", &p.ax, "m/s^2", "horizontal acceleration of the last step"},
          {"ay", &p.ay, "m/s^2", "vertical acceleration of the last step"},
          {"mass", &p.mass, units(g).mass,
           ring ? "mass of the particle's ring about the axis"
                : (p.dim == 3 ? "mass of the particle" : "mass per metre of depth")},
          {"density", &p.density, "kg/m^3", "density"},
          {"sxx", &p.sxx, "Pa", "Cauchy stress xx (tension positive)"},
          {"syy", &p.syy, "Pa", "Cauchy stress yy (tension positive)"},
          {"sxy", &p.sxy, "Pa", "Cauchy stress xy"},
          {"szz", &p.szz, "Pa", ring ? "Cauchy stress zz (hoop)" : "Cauchy stress zz (out of plane)"},
          {"plastic_strain", &p.plastic_strain, "-", "accumulated equivalent plastic strain"},
          {"volumetric_strain", &p.volumetric_strain, "-", "volumetric strain"},
          {"volumetric_strain_min", &p.volumetric_strain_min, "-",
           "most compressive volumetric strain reached"}};
  if (p.dim == 3) {
    f[0].long_name = "horizontal position x";
    f[11].long_name = "Cauchy stress zz";
    f.insert(f.end(), {{"z", &p.z, "m", "horizontal position z"},
                       {"vz", &p.vz, "m/s", "velocity z"},
                       {"az", &p.az, "m/s^2", "acceleration z of the last step"},
                       {"sxz", &p.sxz, "Pa", "Cauchy stress xz"},
                       {"syz", &p.syz, "Pa", "Cauchy stress yz"}});
  }
  return f;
}

// Why a snapshot was written (its `trigger` attribute). A resumed run continues from the
// last snapshot that is not a failure; an interrupt snapshot is off the schedule, so it is
// dropped once its state is read and the file continues as the uninterrupted run's.
enum class Trigger { start, schedule, interrupt, failure, end };

const char* trigger_name(Trigger t) {
  switch (t) {
    case Trigger::start:
      return "start";
    case Trigger::schedule:
      return "schedule";
    case Trigger::interrupt:
      return "interrupt";
    case Trigger::failure:
      return "failure";
    case Trigger::end:
      return "end";
  }
  return "schedule";
}

const char* shape_name(Wall3::Shape shape) {
  switch (shape) {
    case Wall3::Shape::plane:
      return "plane";
    case Wall3::Shape::box:
      return "box";
    case Wall3::Shape::cylinder:
      return "cylinder";
    case Wall3::Shape::cone:
      return "cone";
    case Wall3::Shape::mesh:
      return "mesh";
  }
  return "plane";
}

// The gas phase of a run, or nullptr.
const GasPhase* gas_of(const Solver& s) {
  return s.gas();
}
const GasPhase3* gas_of(const Solver3& s) {
  return s.gas();
}

// A solver continuing from a snapshot's state.
void emplace_from(std::optional<Solver>& solver, const Scenario& scenario, Snapshot& snap) {
  solver.emplace(scenario.setup, std::move(snap.particles), snap.time, snap.step,
                 snap.discharged_mass, true, &snap.gas_state);
}
void emplace_from(std::optional<Solver3>& solver, const Scenario& scenario, Snapshot& snap) {
  solver.emplace(scenario.setup, std::move(snap.particles), snap.time, snap.step,
                 snap.discharged_mass, true, &snap.gas_state);
}

xdmf::Grid snapshot_grid(std::size_t index, double time, hsize_t n, int dim) {
  const std::string group = snapshot_group(index);
  xdmf::Grid grid;
  grid.topology = xdmf::Grid::Topology::polyvertex;
  grid.time = time;
  grid.nx = n;
  auto ref = [&](const std::string& name, const char* type = "Float", int precision = 8) {
    xdmf::DataRef r;
    r.dataset = group + "/" + name;
    r.dims = {n};
    r.number_type = type;
    r.precision = precision;
    return r;
  };
  grid.geometry = ref(dim == 3 ? "xyz" : "xy");
  grid.geometry.dims = {n, static_cast<hsize_t>(dim)};
  xdmf::Attribute velocity{"velocity", xdmf::Attribute::Type::vector,
                           xdmf::Attribute::Center::node, ref("velocity", "Float", 4)};
  velocity.data.dims = {n, 3};
  grid.attributes.push_back(velocity);
  for (const char* name : {"density", "sxx", "syy", "sxy", "plastic_strain"})
    grid.attributes.push_back(
        {name, xdmf::Attribute::Type::scalar, xdmf::Attribute::Center::node, {ref(name)}});
  grid.attributes.push_back({"material",
                             xdmf::Attribute::Type::scalar,
                             xdmf::Attribute::Center::node,
                             {ref("material", "Int", 4)}});
  return grid;
}

// The walls as one surface for viewers (docs/formats.md, /walls/surface): 3-D walls as
// triangles within the domain (walls3d.h wall_surface), 2-D polylines as segments in the
// plane z = 0; each vertex knows its wall, so that a moving wall's vertices follow it.
struct WallMesh {
  std::vector<Eigen::Vector3d> vertices;  // at rest
  std::vector<std::int32_t> wall;         // per vertex
  std::vector<std::int32_t> cells;        // cell_nodes indices per cell
  int cell_nodes = 2;
  bool moving = false;
  std::size_t cell_count() const { return cells.size() / static_cast<std::size_t>(cell_nodes); }
};

WallMesh wall_mesh(const SolverSetup& setup) {
  WallMesh m;
  const Domain& d = setup.domain;
  const Box3 box{{d.x_min, d.y_min, d.z_min}, {d.x_max, d.y_max, d.z_max}};
  for (std::size_t w = 0; w < setup.walls_3d.size(); ++w) {
    m.cell_nodes = 3;
    m.moving = m.moving || setup.walls_3d[w].motion.moves();
    const TriangleSurface surface = wall_surface(setup.walls_3d[w], box);
    const auto base = static_cast<std::int32_t>(m.vertices.size());
    m.vertices.insert(m.vertices.end(), surface.vertices.begin(), surface.vertices.end());
    m.wall.resize(m.vertices.size(), static_cast<std::int32_t>(w));
    for (const auto& t : surface.triangles)
      for (std::uint32_t k : t)
        m.cells.push_back(base + static_cast<std::int32_t>(k));
  }
  for (std::size_t w = 0; w < setup.walls.size(); ++w) {
    const Wall& wall = setup.walls[w];
    m.moving = m.moving || wall.motion.moves();
    const auto base = static_cast<std::int32_t>(m.vertices.size());
    for (const Eigen::Vector2d& q : wall.points)
      m.vertices.emplace_back(q.x(), q.y(), 0.0);
    m.wall.resize(m.vertices.size(), static_cast<std::int32_t>(w));
    for (std::int32_t k = 0; k + 1 < static_cast<std::int32_t>(wall.points.size()); ++k) {
      m.cells.push_back(base + k);
      m.cells.push_back(base + k + 1);
    }
  }
  return m;
}

// Where the wall vertices are at time t, and their velocity, interleaved.
void place_wall_mesh(const WallMesh& m, const SolverSetup& setup, double t,
                     std::vector<double>& xyz, std::vector<float>& velocity) {
  xyz.assign(3 * m.vertices.size(), 0.0);
  velocity.assign(3 * m.vertices.size(), 0.0f);
  for (std::size_t k = 0; k < m.vertices.size(); ++k) {
    const auto w = static_cast<std::size_t>(m.wall[k]);
    Eigen::Vector3d d = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero();
    if (!setup.walls_3d.empty()) {
      d = wall_displacement(setup.walls_3d[w].motion, t);
      v = wall_velocity(setup.walls_3d[w].motion, t);
    } else {
      d.head<2>() = wall_displacement(setup.walls[w].motion, t);
      v.head<2>() = wall_velocity(setup.walls[w].motion, t);
    }
    for (int a = 0; a < 3; ++a) {
      xyz[3 * k + a] = m.vertices[k][a] + d[a];
      velocity[3 * k + a] = static_cast<float>(v[a]);
    }
  }
}

// The walls' grid of snapshot `index`: the surface at rest, or where the snapshot put it.
xdmf::Grid wall_grid(std::size_t index, double time, hsize_t vertices, hsize_t cells,
                     int cell_nodes, bool moving) {
  xdmf::Grid grid;
  grid.topology = cell_nodes == 3 ? xdmf::Grid::Topology::triangles : xdmf::Grid::Topology::segments;
  grid.time = time;
  grid.nx = cells;
  grid.connectivity = {"/walls/surface/cells", {cells, static_cast<hsize_t>(cell_nodes)}, "Int", 4};
  const std::string at = moving ? snapshot_group(index) + "/wall_" : "/walls/surface/";
  grid.geometry = {at + "xyz", {vertices, 3}, "Float", 8};
  grid.attributes.push_back({"velocity", xdmf::Attribute::Type::vector,
                             xdmf::Attribute::Center::node,
                             {at + "velocity", {vertices, 3}, "Float", 4}});
  grid.attributes.push_back({"wall", xdmf::Attribute::Type::scalar, xdmf::Attribute::Center::node,
                             {"/walls/surface/wall", {vertices}, "Int", 4}});
  return grid;
}

class ResultWriter {
 public:
  // A new file.
  ResultWriter(const RunOptions& o, const Scenario& s, const config::Config& c)
      : file_(o.output, h5::File::Mode::create), xmf_(sidecar_path(o.output, ".xmf")) {
    file_.write_header("sph", kResultFormatVersion, c.to_toml());
    h5::write_attribute(file_.id(), "complete", std::int64_t{0});
    h5::write_attribute(file_.id(), "resumed", std::int64_t{0});
    h5::create_group(file_.id(), "/snapshots");
    steps_.emplace(file_.id(), "/snapshots/step", std::vector<hsize_t>{},
                   h5::Meta{"-", "step number of each snapshot"});
    counts_.emplace(file_.id(), "/snapshots/particles", std::vector<hsize_t>{},
                    h5::Meta{"-", "particles in each snapshot"});
    times_.emplace(file_.id(), "/snapshots/time", std::vector<hsize_t>{},
                   h5::Meta{"s", "simulated time of each snapshot"});
    h5::write_attribute(file_.id(), "scenario_type", s.type);
    // Where the configuration's relative paths (a mesh wall's STL file) lead, so that
    // the stored configuration rebuilds the same rig from anywhere (compare, render).
    {
      std::error_code ec;
      const std::filesystem::path folder =
          std::filesystem::absolute(c.source_file().parent_path(), ec);
      h5::write_attribute(file_.id(), "scenario_folder", ec ? std::string() : folder.string());
    }
    h5::write_attribute(file_.id(), "spacing", s.setup.params.spacing);
    h5::write_attribute(file_.id(), "dimensions", std::int64_t{s.particles.dim});
    h5::write_attribute(file_.id(), "stiffness_scale", s.stiffness_scale);
    if (s.setup.gas.enabled) {
      // Where the snapshots' gas_pressure cells lie: rows from y_min, columns from x_min
      // (in 3-D layers from z_min).
      h5::write_attribute(file_.id(), "gas_x_min", s.setup.gas.x_min);
      h5::write_attribute(file_.id(), "gas_y_min", s.setup.gas.y_min);
      if (s.particles.dim == 3)
        h5::write_attribute(file_.id(), "gas_z_min", s.setup.gas.z_min);
      h5::write_attribute(file_.id(), "gas_cell", s.setup.gas.cell);
    }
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
    for (std::size_t w = 0; w < s.setup.walls_3d.size(); ++w) {
      const Wall3& wall = s.setup.walls_3d[w];
      h5::Handle g = h5::create_group(file_.id(), "/walls/" + std::to_string(w));
      h5::write_attribute(g.get(), "name", wall.name);
      h5::write_attribute(g.get(), "friction", wall.friction);
      h5::write_attribute(g.get(), "shape", std::string(shape_name(wall.shape)));
    }
    walls_ = wall_mesh(s.setup);
    if (!walls_.vertices.empty()) {
      std::vector<double> xyz;
      std::vector<float> velocity;
      place_wall_mesh(walls_, s.setup, -std::numeric_limits<double>::infinity(), xyz, velocity);
      const hsize_t nv = walls_.vertices.size();
      h5::Handle g = h5::create_group(file_.id(), "/walls/surface");
      h5::write_dataset(file_.id(), "/walls/surface/xyz", xyz.data(), {nv, 3},
                        {"m", "wall surface vertices at rest: the XDMF geometry of the walls"});
      h5::write_dataset(file_.id(), "/walls/surface/velocity", velocity.data(), {nv, 3},
                        {"m/s", "wall velocity at rest (zero)"});
      h5::write_dataset(file_.id(), "/walls/surface/wall", walls_.wall.data(), {nv},
                        {"-", "wall index (/walls/K) of each vertex"});
      h5::write_dataset(file_.id(), "/walls/surface/cells", walls_.cells.data(),
                        {walls_.cell_count(), static_cast<hsize_t>(walls_.cell_nodes)},
                        {"-", walls_.cell_nodes == 3 ? "triangles: vertex indices"
                                                     : "segments: vertex indices"});
      h5::write_attribute(g.get(), "moving", std::int64_t{walls_.moving ? 1 : 0});
    }
    dim_ = s.particles.dim;
    file_.flush();
  }

  // An existing file, continued after its first `keep` snapshots: every later snapshot
  // (and a partly written one) is removed and the sidecar rewritten to match.
  ResultWriter(const RunOptions& o, std::size_t keep)
      : file_(o.output, h5::File::Mode::read_write),
        xmf_(sidecar_path(o.output, ".xmf")),
        count_(keep) {
    const hid_t root = file_.id();
    steps_.emplace(h5::Stack<std::int64_t>::open(root, "/snapshots/step"));
    counts_.emplace(h5::Stack<std::int64_t>::open(root, "/snapshots/particles"));
    times_.emplace(h5::Stack<double>::open(root, "/snapshots/time"));
    steps_->truncate(keep);
    counts_->truncate(keep);
    times_->truncate(keep);
    for (std::size_t k = keep; h5::exists(root, snapshot_group(k)); ++k)
      H5Ldelete(root, snapshot_group(k).c_str(), H5P_DEFAULT);
    h5::write_attribute(root, "complete", std::int64_t{0});
    const std::int64_t resumed =
        h5::has_attribute(root, "resumed") ? h5::read_integer_attribute(root, "resumed") : 0;
    h5::write_attribute(root, "resumed", resumed + 1);
    file_.flush();
    const auto times = h5::read_dataset<double>(root, "/snapshots/time").data;
    const auto counts = h5::read_dataset<std::int64_t>(root, "/snapshots/particles").data;
    dim_ = h5::has_attribute(root, "dimensions")
               ? static_cast<int>(h5::read_integer_attribute(root, "dimensions"))
               : 2;
    if (h5::exists(root, "/walls/surface/cells")) {
      // The walls as the run that wrote the file laid them out (the vertices at rest,
      // their walls); a resumed run places them with its own scenario's motion.
      const auto xyz = h5::read_dataset<double>(root, "/walls/surface/xyz");
      const auto cells = h5::read_dataset<std::int32_t>(root, "/walls/surface/cells");
      walls_.wall = h5::read_dataset<std::int32_t>(root, "/walls/surface/wall").data;
      for (std::size_t k = 0; k + 2 < xyz.data.size(); k += 3)
        walls_.vertices.emplace_back(xyz.data[k], xyz.data[k + 1], xyz.data[k + 2]);
      walls_.cells = cells.data;
      walls_.cell_nodes = static_cast<int>(cells.dims.at(1));
      h5::Handle g = h5::open_group(root, "/walls/surface");
      walls_.moving = h5::read_integer_attribute(g.get(), "moving") != 0;
    }
    for (std::size_t k = 0; k < keep; ++k)
      add_grids(k, times[k], static_cast<hsize_t>(counts[k]));
    if (!xmf_.empty())  // none beside a device
      xdmf::write_time_series(xmf_, file_.path().filename().string(), grids_);
  }

  template <class S>
  void write(const S& solver, Trigger trigger) {
    const Particles& p = solver.particles();
    // Room for the whole snapshot first: on a full disk the file stays as the last
    // snapshot left it (see h5::File::reserve). Object headers and the stacks' chunks
    // take a few kilobytes; the slack covers them many times over.
    std::uint64_t bytes =
        p.size() * (sizeof(std::int32_t) + sizeof(std::int64_t) + 2 * sizeof(double) + 3 * sizeof(float)) +
        (walls_.moving ? walls_.vertices.size() * (3 * sizeof(double) + 3 * sizeof(float)) : 0);
    for (const Field& f : fields(p))
      bytes += f.data->size() * sizeof(double);
    if (const auto* gas = gas_of(solver))
      bytes += (gas->state().size() + gas->pressure().size()) * sizeof(double);
    file_.reserve(bytes + bytes / 4 + (std::uint64_t{1} << 16));
    const std::string group = snapshot_group(count_);
    h5::Handle g = h5::create_group(file_.id(), group);
    const hsize_t n = p.size();
    for (const Field& f : fields(p, solver.setup().params.geometry))
      h5::write_dataset(file_.id(), group + "/" + f.name, f.data->data(), {n},
                        {f.units, f.long_name});
    h5::write_dataset(file_.id(), group + "/material", p.material.data(), {n},
                      {"-", "material index"});
    h5::write_dataset(file_.id(), group + "/id", p.id.data(), {n}, {"-", "particle id"});
    {
      // The XDMF geometry and vector, interleaved (docs/formats.md).
      const std::size_t d = p.dim == 3 ? 3 : 2;
      std::vector<double> xy(d * p.size());
      std::vector<float> velocity(3 * p.size(), 0.0f);
      for (std::size_t i = 0; i < p.size(); ++i) {
        xy[d * i] = p.x[i];
        xy[d * i + 1] = p.y[i];
        velocity[3 * i] = static_cast<float>(p.vx[i]);
        velocity[3 * i + 1] = static_cast<float>(p.vy[i]);
        if (d == 3) {
          xy[d * i + 2] = p.z[i];
          velocity[3 * i + 2] = static_cast<float>(p.vz[i]);
        }
      }
      if (d == 3) {
        h5::write_dataset(file_.id(), group + "/xyz", xy.data(), {n, 3},
                          {"m", "position (x, y, z): the XDMF geometry"});
        h5::write_dataset(file_.id(), group + "/velocity", velocity.data(), {n, 3},
                          {"m/s", "velocity (vx, vy, vz): the XDMF vector"});
      } else {
        h5::write_dataset(file_.id(), group + "/xy", xy.data(), {n, 2},
                          {"m", "position (x, y): the XDMF geometry"});
        h5::write_dataset(file_.id(), group + "/velocity", velocity.data(), {n, 3},
                          {"m/s", "velocity (vx, vy, 0): the XDMF vector"});
      }
    }
    if (walls_.moving) {
      std::vector<double> xyz;
      std::vector<float> velocity;
      place_wall_mesh(walls_, solver.setup(), solver.time(), xyz, velocity);
      const hsize_t nv = walls_.vertices.size();
      h5::write_dataset(file_.id(), group + "/wall_xyz", xyz.data(), {nv, 3},
                        {"m", "wall surface vertices (/walls/surface) at this time"});
      h5::write_dataset(file_.id(), group + "/wall_velocity", velocity.data(), {nv, 3},
                        {"m/s", "wall velocity at the surface vertices"});
    }
    if (const auto* gas = gas_of(solver)) {
      const std::vector<double> state = gas->state();
      h5::write_dataset(file_.id(), group + "/gas_state", state.data(), {state.size()},
                        {"-", "gas phase between solves: face fluxes [m/s] and pressure [Pa]"});
      // [ny, nx] in plane strain, [nz, ny, nx] in 3-D: x fastest.
      std::vector<hsize_t> shape;
      for (int a = gas->dimensions - 1; a >= 0; --a)
        shape.push_back(static_cast<hsize_t>(gas->cells(a)));
      h5::write_dataset(
          file_.id(), group + "/gas_pressure", gas->pressure().data(), shape,
          {"Pa", gas->dimensions == 3 ? "gauge pressure of the air in the pores, by cell layer "
                                        "from z_min and row from y_min"
                                      : "gauge pressure of the air in the pores, by cell row from "
                                        "y_min"});
    }
    h5::write_attribute(g.get(), "time", solver.time());
    h5::write_attribute(g.get(), "step", solver.step_count());
    h5::write_attribute(g.get(), "dt", solver.last_dt());
    h5::write_attribute(g.get(), "discharged_mass", solver.discharged_mass());
    h5::write_attribute(g.get(), "trigger", std::string(trigger_name(trigger)));
    const std::int64_t step = solver.step_count(), particles = static_cast<std::int64_t>(n);
    const double time = solver.time();
    steps_->append(&step);
    counts_->append(&particles);
    times_->append(&time);  // last: its length counts the finished snapshots
    ++count_;
    file_.flush();

    add_grids(count_ - 1, solver.time(), n);
    if (!xmf_.empty())  // none beside a device
      xdmf::write_time_series(xmf_, file_.path().filename().string(), grids_);
  }

  std::size_t count() const { return count_; }
  void write_attribute(const std::string& name, double value) {
    h5::write_attribute(file_.id(), name, value);
    file_.flush();
  }
  void mark_complete() {
    h5::write_attribute(file_.id(), "complete", std::int64_t{1});
    file_.flush();
  }

 private:
  h5::File file_;
  std::optional<h5::Stack<std::int64_t>> steps_, counts_;
  std::optional<h5::Stack<double>> times_;
  std::filesystem::path xmf_;
  // Per snapshot the particles' grid and, where there are walls, theirs.
  void add_grids(std::size_t index, double time, hsize_t particles) {
    std::vector<xdmf::Grid> step{snapshot_grid(index, time, particles, dim_)};
    if (!walls_.vertices.empty())
      step.push_back(wall_grid(index, time, walls_.vertices.size(), walls_.cell_count(),
                               walls_.cell_nodes, walls_.moving));
    grids_.push_back(std::move(step));
  }

  std::vector<std::vector<xdmf::Grid>> grids_;
  WallMesh walls_;
  std::size_t count_ = 0;
  int dim_ = 2;
};

struct SeriesRow {
  double runout = 0.0, height = 0.0, front = 0.0, mass_front = 0.0, gauge_mass = 0.0,
         gauge_fall = 0.0;
};

// runout and height: the farthest and the highest particle's edge; front: the farthest
// edge of the connected deposit, a particle with at least kFrontNeighbours material
// neighbours within its support, which a lone grain or a pair thrown ahead of the
// deposit does not move (a chain of grains on the floor, 4 neighbours each on the
// lattice, counts up to its second-last grain).
constexpr std::uint32_t kFrontNeighbours = 3;
// mass_front: the edge of the particle at which the mass summed outwards from x = 0 (the
// back wall, or the axis) reaches kMassFrontShare of the whole. Unlike front it does not
// follow the deposit's thinnest tip: a continuum deposit tapers to a tongue one particle
// thick, which each refinement resolves further out (docs/validation.md, "Column
// collapse"), while the mass behind a fixed share converges.
constexpr double kMassFrontShare = 0.99;

// The reach of the first particle, in order of reach, at which the mass summed from the
// nearest reaches kMassFrontShare of `total`: the farthest twentieth of the particles sorted
// (selected in linear time; a full sort of a million particles every row cost more than the
// row's other work), scanned from the far end for the mass beyond the front, and the whole
// sorted where that twentieth holds too little of the mass.
double mass_front(std::vector<std::pair<double, double>>& reach_mass, double total) {
  const std::size_t n = reach_mass.size();
  if (n == 0)
    return 0.0;
  const double beyond = (1.0 - kMassFrontShare) * total;
  for (std::size_t tail : {std::min(n, std::max<std::size_t>(64, n / 20)), n}) {
    const auto first = reach_mass.end() - static_cast<std::ptrdiff_t>(tail);
    std::nth_element(reach_mass.begin(), first, reach_mass.end());
    std::sort(first, reach_mass.end());
    // The mass beyond particle k, summed from the far end, until particle k-1 would add more
    // than `beyond`: k is then the first whose mass from the nearest reaches the share.
    double after = 0.0;
    std::size_t k = n - 1;
    const std::size_t start = n - tail;
    while (k > start && after + reach_mass[k].second <= beyond) {
      after += reach_mass[k].second;
      --k;
    }
    if (k > start || start == 0 || after + reach_mass[k].second > beyond)
      return reach_mass[k].first;
  }
  return reach_mass.front().first;
}
// In 3-D, runout and the fronts are horizontal distances from the vertical axis x = z = 0
// (the runout radius of a column collapse).
template <class S>
SeriesRow measure(const S& solver, const Gauge& gauge) {
  SeriesRow r;
  const Particles& p = solver.particles();
  const double half = 0.5 * solver.setup().params.spacing;
  r.runout = -1e300;
  r.height = -1e300;
  r.front = -1e300;
  std::vector<std::pair<double, double>> reach_mass(p.size());
  double total_mass = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double reach =
        p.dim == 3 ? std::sqrt(p.x[i] * p.x[i] + p.z[i] * p.z[i]) + half : p.x[i] + half;
    reach_mass[i] = {reach, p.mass[i]};
    total_mass += p.mass[i];
    r.runout = std::max(r.runout, reach);
    r.height = std::max(r.height, p.y[i] + half);
    if (solver.material_neighbours(i) >= kFrontNeighbours)
      r.front = std::max(r.front, reach);
    if (gauge.active && p.x[i] > gauge.x_min && p.x[i] < gauge.x_max && p.y[i] > gauge.y_min &&
        p.y[i] < gauge.y_max && (p.dim != 3 || (p.z[i] > gauge.z_min && p.z[i] < gauge.z_max))) {
      r.gauge_mass += p.mass[i];
      r.gauge_fall = std::max(r.gauge_fall, -p.vy[i]);
    }
  }
  if (p.size() == 0)
    r.runout = r.height = 0.0;
  if (r.front == -1e300)
    r.front = 0.0;
  r.mass_front = mass_front(reach_mass, total_mass);
  return r;
}

config::Config stored_configuration(const config::Config& c, const std::string& stored_toml,
                                    const std::filesystem::path& file, const std::string& key) {
  try {
    return config::Config::resolve_text(c.schema(), stored_toml, file.string());
  } catch (const ConfigError& e) {
    c.fail(key,
           std::string("the configuration of ") + file.string() + " does not resolve: " + e.what());
  }
}

void check_same_scenario(const config::Config& c, const std::string& stored_toml,
                         const std::filesystem::path& file) {
  const config::Config stored = stored_configuration(c, stored_toml, file, "restart.file");
  const auto d = config::first_difference(c, stored, is_physics_key);
  if (d)
    c.fail("restart.file", file.string() + " is a snapshot of another scenario: " + d->key + " = " +
                               d->other_value + " there, " + d->value + " here");
}

// Keys that do not change what a run computes: a resumed run may set them otherwise.
bool is_run_only_key(const std::string& key) {
  return key == "solver.threads" || key == "solver.neighbour_skin" || key == "restart.resume" ||
         key == "output.file";
}

void check_same_run(const config::Config& c, const std::string& stored_toml,
                    const std::filesystem::path& file) {
  const config::Config stored = stored_configuration(c, stored_toml, file, "restart.resume");
  const auto d = config::first_difference(
      c, stored, [](const std::string& key) { return !is_run_only_key(key); });
  if (d) {
    const std::string then = d->other_value == "(unset)"
                                 ? "without " + d->key
                                 : "with " + d->key + " = " + d->other_value;
    c.fail(d->key, file.string() + " was written " + then +
                       ": a run continues only with the configuration it was started with");
  }
}

// The first scheduled snapshot time after `time` when the run started at `start`: the
// same sum of intervals the run loop forms, so that a resumed run snapshots at the same
// steps as the uninterrupted one.
double next_snapshot_time(double start, double time, double interval) {
  if (interval <= 0.0)
    return 0.0;
  double next = (std::floor(start / interval + 1e-9) + 1.0) * interval;
  while (next <= time + 1e-12 * interval)
    next += interval;
  return next;
}

// CSV rows of the time series up to and including step `step` of a run that started at
// step `start_step`: the row of the start and one every `every` steps.
std::size_t series_rows(std::int64_t start_step, std::int64_t step, std::int64_t every) {
  return static_cast<std::size_t>(1 + step / every - start_step / every);
}

// Where a resumed run continues, read from its own output file.
struct ResumePoint {
  bool started = false;     // the file holds at least one finished snapshot
  bool complete = false;    // the run had finished: nothing to do
  std::size_t keep = 0;     // snapshots kept (0: none finished, start anew)
  Snapshot state;           // the state the run continues from
  bool state_kept = false;  // that state is snapshot keep - 1 (else it was dropped)
  double start_time = 0.0;  // the run's first snapshot
  std::int64_t start_step = 0;
};

Snapshot read_snapshot_from(const h5::File& file, const std::filesystem::path& path,
                            std::size_t index);

ResumePoint find_resume_point(const config::Config& c, const RunOptions& o,
                              const Scenario& scenario) {
  const std::filesystem::path& path = o.output;
  h5::File file(path, h5::File::Mode::read);  // InputError: not HDF5, unreadable, locked
  const hid_t root = file.id();
  if (!h5::has_attribute(root, "grainflow_kind") ||
      h5::read_string_attribute(root, "grainflow_kind") != "sph")
    throw InputError(path.string() + ": not an SPH result file (grainflow simulate), cannot " +
                     "resume it");
  const std::int64_t version = h5::read_integer_attribute(root, "grainflow_format_version");
  if (version != kResultFormatVersion)
    throw InputError(path.string() + ": SPH result format " + std::to_string(version) +
                     ", this grainflow writes format " + std::to_string(kResultFormatVersion) +
                     ": cannot resume it");
  for (const char* name : {"config", "complete"})
    if (!h5::has_attribute(root, name))
      throw InputError(path.string() + ": no root attribute '" + name +
                       "': the file is corrupt and cannot be resumed");
  check_same_run(c, h5::read_string_attribute(root, "config"), path);

  ResumePoint r;
  // The length of a 1-D stack; anything else is not what this program wrote.
  auto length = [&](const char* name) {
    if (!h5::exists(root, name))
      throw InputError(path.string() + ": no " + name +
                       ": the file is corrupt and cannot be resumed");
    const auto dims = h5::dataset_dims(root, name);
    if (dims.size() != 1)
      throw InputError(path.string() + ": " + name +
                       " is not a 1-D stack: the file is corrupt and cannot be resumed");
    return static_cast<std::size_t>(dims[0]);
  };
  // /snapshots/time is appended last: its length counts the finished snapshots.
  const std::size_t finished = length("/snapshots/time");
  for (const char* name : {"/snapshots/step", "/snapshots/particles"})
    if (length(name) < finished)
      throw InputError(path.string() + ": " + name + " is shorter than /snapshots/time: the " +
                       "file is corrupt and cannot be resumed");
  if (finished == 0)
    return r;
  r.started = true;
  r.complete = h5::read_integer_attribute(root, "complete") != 0;
  const auto steps = h5::read_dataset<std::int64_t>(root, "/snapshots/step").data;
  r.start_step = steps[0];
  r.start_time = h5::read_dataset<double>(root, "/snapshots/time").data[0];
  auto trigger = [&](std::size_t k) {
    h5::Handle g = h5::open_group(root, snapshot_group(k));
    return h5::has_attribute(g.get(), "trigger") ? h5::read_string_attribute(g.get(), "trigger")
                                                 : std::string("schedule");
  };
  std::size_t from = finished - 1;
  if (r.complete) {
    r.keep = finished;
    r.state = read_snapshot_from(file, path, from);
    return r;
  }
  // A kill can land while HDF5 writes a snapshot's metadata, so that the stacks count a
  // snapshot whose group did not reach the file whole: that one is not finished either.
  std::optional<Snapshot> state;
  while (!state) {
    try {
      state = read_snapshot_from(file, path, from);
      // A failure snapshot holds the state the step broke down in: continue before it.
      if (from > 0 && trigger(from) == "failure") {
        state.reset();
        --from;
      }
    } catch (const std::exception&) {
      if (from == 0)
        throw;
      --from;
    }
  }
  r.state = std::move(*state);
  r.state_kept = trigger(from) != "interrupt" && trigger(from) != "failure";
  r.keep = r.state_kept ? from + 1 : from;
  for (std::int32_t m : r.state.particles.material)
    if (m < 0 || static_cast<std::size_t>(m) >= scenario.setup.materials.size())
      throw InputError(path.string() + ": a particle has an unknown material");
  return r;
}

// Cuts the time series back to its first `rows` rows (after the header) and opens it for
// appending; InputError when it holds fewer, since then it cannot be continued.
// A series whose header is not `header` (written by a version with other columns) is
// refused: appending rows of other columns would leave a table no reader can trust.
std::ofstream continue_series(const std::filesystem::path& path, std::size_t rows,
                              const std::string& header) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw InputError(path.string() + ": the time series of the run is missing, cannot resume it");
  std::string text, line;
  std::size_t lines = 0;
  while (lines < rows + 1 && std::getline(in, line)) {
    if (in.eof())  // a last line without its newline was cut off by the kill
      break;
    if (lines == 0 && line + '\n' != header)
      throw InputError(path.string() +
                       ": its columns are not the ones this version writes (a run of another "
                       "version?), cannot resume it; start it anew or restart from a snapshot "
                       "into a new file with --restart.file");
    text += line;
    text += '\n';
    ++lines;
  }
  if (lines < rows + 1)
    throw InputError(path.string() + ": holds " + std::to_string(lines > 0 ? lines - 1 : 0) +
                     " rows, the snapshot to continue from needs " + std::to_string(rows) +
                     ": cannot resume it");
  in.close();
  write_text_file_atomic(path, text);
  std::ofstream out(path, std::ios::app);
  if (!out)
    throw OutputError("cannot write the time series " + path.string());
  return out;
}

// The values of the column `name` of a time series (none when it has no such column).
std::vector<double> read_column(const std::filesystem::path& path, const std::string& name) {
  const auto fields = [](const std::string& row) {
    std::vector<std::string> out;
    std::istringstream in(row);
    for (std::string f; std::getline(in, f, ',');)
      out.push_back(f);
    return out;
  };
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = fields(line);
  const auto column =
      static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  std::vector<double> values;
  if (column == header.size())
    return values;
  while (std::getline(in, line)) {
    const std::vector<std::string> row = fields(line);
    if (column < row.size())
      values.push_back(std::strtod(row[column].c_str(), nullptr));
  }
  return values;
}

// The largest value in the column `name` of a time series (0 when it has none), so that
// a resumed run reports the maximum over the whole run.
double max_of_column(const std::filesystem::path& path, const std::string& name) {
  double best = 0.0;
  for (double v : read_column(path, name))
    best = std::max(best, v);
  return best;
}

// The mean discharge rate over [t0, t1] from the time series' discharged mass, linearly
// interpolated between its rows (the same figure for a run and its resumed copy).
double discharge_rate(const std::filesystem::path& series, Geometry g, double t0, double t1) {
  const std::vector<double> t = read_column(series, "time [s]");
  const std::vector<double> m =
      read_column(series, std::string("discharged_mass [") + units(g).mass + "]");
  auto at = [&](double time) {
    for (std::size_t k = 1; k < std::min(t.size(), m.size()); ++k)
      if (t[k] >= time) {
        const double f = t[k] > t[k - 1] ? (time - t[k - 1]) / (t[k] - t[k - 1]) : 1.0;
        return m[k - 1] + f * (m[k] - m[k - 1]);
      }
    return m.empty() ? 0.0 : m.back();
  };
  return (at(t1) - at(t0)) / (t1 - t0);
}

std::string series_header(const SolverSetup& setup) {
  const Units u = units(setup.params.geometry);
  const std::string force = std::string(" [") + u.force + "]";
  std::string h = std::string("time [s],dt [s],kinetic_energy [") + u.energy +
                  "],discharged_mass [" + u.mass +
                  "],runout [m],height [m],particles [-],gauge_fill [-],"
                  "gauge_max_fall_speed [m/s],gas_max_pressure [Pa],front [m],mass_front [m]";
  for (const Wall& w : setup.walls)
    h += ",fx " + w.name + force + ",fy " + w.name + force;
  for (const Wall3& w : setup.walls_3d)
    h += ",fx " + w.name + force + ",fy " + w.name + force + ",fz " + w.name + force;
  return h + ",base_load" + force + "\n";
}

}  // namespace

RunOptions run_options(const config::Config& c) {
  RunOptions o;
  o.output = c.string("output.file");
  o.series = c.string("output.series");
  if (o.series.empty()) {
    // Beside the result; for a device (-o /dev/null) into the device itself, not /dev.
    o.series = sidecar_path(o.output, ".csv");
    if (o.series.empty())
      o.series = o.output;
  }
  o.snapshot_every = c.integer("output.snapshot_every");
  o.snapshot_interval = c.real("output.snapshot_interval");
  o.series_every = c.integer("output.series_every");
  if (c.has("restart.file"))
    o.restart_file = c.string("restart.file");
  o.restart_snapshot = c.integer("restart.snapshot");
  o.resume = c.boolean("restart.resume");
  o.threads = static_cast<int>(c.integer("solver.threads"));
  if (c.has("output.flow_window")) {
    const std::vector<double> w = c.reals("output.flow_window");
    if (!(w[0] >= 0.0 && w[0] < w[1] && w[1] <= c.real("time.end"))) {
      std::ostringstream msg;
      msg << "[" << w[0] << ", " << w[1] << "] s is not a window within the run, "
          << "0 <= t0 < t1 <= time.end = " << c.real("time.end") << " s";
      c.fail("output.flow_window", msg.str());
    }
    o.flow_window = std::make_pair(w[0], w[1]);
  }
  return o;
}

namespace {

Snapshot read_snapshot_from(const h5::File& file, const std::filesystem::path& path,
                            std::size_t index) {
  Snapshot s;
  const auto time_dims = h5::dataset_dims(file.id(), "/snapshots/time");
  s.count = time_dims.size() == 1 ? static_cast<std::size_t>(time_dims[0]) : 0;
  s.config_toml = h5::read_string_attribute(file.id(), "config");
  const std::string group = snapshot_group(index);
  h5::Handle g = h5::open_group(file.id(), group);
  s.time = h5::read_real_attribute(g.get(), "time");
  s.step = h5::read_integer_attribute(g.get(), "step");
  s.discharged_mass = h5::read_real_attribute(g.get(), "discharged_mass");
  Particles& p = s.particles;
  auto x = h5::read_dataset<double>(file.id(), group + "/x");
  p.dim = h5::exists(file.id(), group + "/z") ? 3 : 2;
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
  if (h5::exists(file.id(), group + "/gas_state"))
    s.gas_state = h5::read_dataset<double>(file.id(), group + "/gas_state").data;
  return s;
}

}  // namespace

Snapshot read_snapshot(const std::filesystem::path& path, std::int64_t index) {
  h5::File file = h5::open_grainflow_file(path, "sph", nullptr, kResultFormatVersion);
  if (!h5::exists(file.id(), "/snapshots/time"))
    throw InputError(path.string() + ": holds no snapshot");
  const auto time_dims = h5::dataset_dims(file.id(), "/snapshots/time");
  const std::size_t count = time_dims.size() == 1 ? static_cast<std::size_t>(time_dims[0]) : 0;
  if (count == 0)
    throw InputError(path.string() + ": holds no snapshot");
  const std::int64_t last = static_cast<std::int64_t>(count) - 1;
  if (index < 0)
    index = last;
  if (index > last)
    throw InputError(path.string() + ": snapshot " + std::to_string(index) +
                     " requested, the file holds 0.." + std::to_string(last));
  return read_snapshot_from(file, path, static_cast<std::size_t>(index));
}

namespace {

template <class S>
RunSummary run_solver(const Scenario& scenario, const config::Config& config,
                      const RunOptions& o) {
#ifdef _OPENMP
  if (o.threads > 0)
    omp_set_num_threads(o.threads);
#endif
  RunSummary summary;
  std::optional<ResumePoint> resume;
  if (o.resume && std::filesystem::exists(o.output)) {
    resume = find_resume_point(config, o, scenario);
    if (resume->complete) {
      summary.already_complete = true;
      summary.time = resume->state.time;
      summary.steps = resume->state.step;
      summary.snapshots = resume->keep;
      summary.particles = resume->state.particles.size();
      summary.discharged_mass = resume->state.discharged_mass;
      return summary;
    }
    if (!resume->started)
      resume.reset();  // not one snapshot finished: start anew
  }

  std::optional<S> solver;
  std::optional<ResultWriter> writer;
  std::ofstream csv;
  std::int64_t last_snapshot_step = -1;
  double run_start = 0.0;
  if (resume) {
    Snapshot& snap = resume->state;
    log::info("resuming ", o.output.string(), " at t = ", snap.time, " s (step ", snap.step,
              ", snapshot ", resume->state_kept ? resume->keep - 1 : resume->keep, ")");
    if (scenario.setup.gas.enabled && snap.gas_state.empty())
      throw InputError(o.output.string() + ": the snapshot to resume from holds no gas state");
    emplace_from(solver, scenario, snap);
    writer.emplace(o, resume->keep);
    csv = continue_series(o.series,
                          series_rows(resume->start_step, solver->step_count(), o.series_every),
                          series_header(scenario.setup));
    summary.max_gauge_fall_speed = max_of_column(o.series, "gauge_max_fall_speed [m/s]");
    if (resume->state_kept)
      last_snapshot_step = solver->step_count();
    run_start = resume->start_time;
  } else {
    if (o.restart_file) {
      Snapshot snap = read_snapshot(*o.restart_file, o.restart_snapshot);
      check_same_scenario(config, snap.config_toml, *o.restart_file);
      for (std::int32_t m : snap.particles.material)
        if (m < 0 || static_cast<std::size_t>(m) >= scenario.setup.materials.size())
          throw InputError(o.restart_file->string() + ": a particle has an unknown material");
      log::info("restarting from ", o.restart_file->string(), " at t = ", snap.time, " s (step ",
                snap.step, ")");
      if (scenario.setup.gas.enabled && snap.gas_state.empty())
        throw InputError(o.restart_file->string() + ": the snapshot holds no gas state");
      if ((snap.particles.dim == 3) != (scenario.setup.params.geometry == Geometry::three_d))
        throw InputError(o.restart_file->string() + ": its snapshots are " +
                         std::to_string(snap.particles.dim) + "-D, the scenario is not");
      emplace_from(solver, scenario, snap);
    } else {
      solver.emplace(scenario.setup, scenario.particles);
    }
    // Both folders first: a bad time-series path must not leave a result file behind.
    check_output_folder(o.output);
    check_output_folder(o.series);
    run_start = solver->time();
  }
  csv.precision(10);
  auto write_row = [&] {
    const SeriesRow r = measure(*solver, scenario.gauge);
    const double fill = scenario.gauge.active ? r.gauge_mass / scenario.gauge.capacity_mass : 0.0;
    summary.gauge_fill_ratio = fill;
    summary.max_gauge_fall_speed = std::max(summary.max_gauge_fall_speed, r.gauge_fall);
    csv << solver->time() << ',' << solver->last_dt() << ',' << solver->kinetic_energy() << ','
        << solver->discharged_mass() << ',' << r.runout << ',' << r.height << ','
        << solver->particles().size() << ',' << fill << ',' << r.gauge_fall << ','
        << (gas_of(*solver) ? gas_of(*solver)->max_pressure() : 0.0) << ',' << r.front << ','
        << r.mass_front;
    const auto loads = solver->wall_loads();
    for (const auto& f : loads.force)
      for (Eigen::Index c = 0; c < f.size(); ++c)
        csv << ',' << f[c];
    csv << ',' << loads.base << '\n';
    csv.flush();
    if (!csv)  // a full disk, /dev/full: the series would be lost without a word
      throw OutputError("cannot write the time series '" + o.series.string() + "' (" +
                        std::strerror(errno) + ")");
  };
  // Each step writes its time-series row before its snapshot, so that a finished snapshot
  // implies every row up to it (a resumed run cuts the series back to that row).
  if (!resume) {
    try {
      writer.emplace(o, scenario, config);
      csv.open(o.series);
      if (!csv)
        throw OutputError("cannot write the time series " + o.series.string());
      csv << series_header(scenario.setup);
      write_row();
      writer->write(*solver, Trigger::start);
    } catch (...) {
      // Not one snapshot finished (a time series on a full disk, a result past a size
      // limit): no result is left, rather than a file with nothing in it.
      writer.reset();
      csv.close();
      for (const std::filesystem::path& made :
           {o.output, o.series, sidecar_path(o.output, ".xmf")}) {
        std::error_code ec;
        if (!made.empty() && std::filesystem::is_regular_file(made, ec))
          std::filesystem::remove(made, ec);
      }
      throw;
    }
    last_snapshot_step = solver->step_count();
  }
  const double interval = o.snapshot_interval;
  double next_time = next_snapshot_time(run_start, solver->time(), interval);
  const auto total = static_cast<std::int64_t>(std::llround(scenario.end_time * 1e6));
  std::optional<Progress> progress;
  if (o.progress)
    progress.emplace("simulate", total, "us simulated");
  const auto started = std::chrono::steady_clock::now();
  while (solver->time() < scenario.end_time) {
    try {
      solver->step();
    } catch (const std::runtime_error& e) {
      writer->write(*solver, Trigger::failure);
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
    if (step % o.series_every == 0)
      write_row();
    if (snap) {
      writer->write(*solver, Trigger::schedule);
      last_snapshot_step = step;
    }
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
        writer->write(*solver, Trigger::interrupt);
      throw Interrupted("interrupted at t = " + std::to_string(solver->time()) +
                        " s; the state was written as snapshot " +
                        std::to_string(writer->count() - 1) + " of " + o.output.string());
    }
  }
  write_row();
  if (last_snapshot_step != solver->step_count())
    writer->write(*solver, Trigger::end);
  csv.close();
  if (!csv)
    throw OutputError("cannot close the time series '" + o.series.string() + "' (" +
                      std::strerror(errno) + ")");
  writer->mark_complete();
  if (progress) {
    progress->update(total);
    progress->finish();
  }
  summary.time = solver->time();
  summary.steps = solver->step_count();
  summary.snapshots = writer->count();
  summary.particles = solver->particles().size();
  summary.discharged_mass = solver->discharged_mass();
  summary.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  summary.wall_corrections = solver->wall_corrections();
  if (o.flow_window) {
    summary.flow_rate = discharge_rate(o.series, scenario.setup.params.geometry,
                                       o.flow_window->first, o.flow_window->second);
    writer->write_attribute("flow_rate", summary.flow_rate);
  }
  return summary;
}

}  // namespace

RunSummary run_simulation(const Scenario& scenario, const config::Config& config,
                          const RunOptions& o) {
  if (scenario.setup.params.geometry == Geometry::three_d)
    return run_solver<Solver3>(scenario, config, o);
  return run_solver<Solver>(scenario, config, o);
}

}  // namespace grainflow::sph
