#include "grainflow/sph/scenario.h"

#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>
#include <sstream>

#include "grainflow/common/error.h"
#include "grainflow/sph/mesh.h"

namespace grainflow::sph {

using config::Config;
using config::Kind;
using config::Schema;

namespace {

std::string number(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

void positive(config::Key& k) {
  k.min = 0.0;
  k.min_exclusive = true;
}

}  // namespace

Schema scenario_schema() {
  Schema s;
  s.choice("scenario.type", "column_collapse",
           {"column_collapse", "die_filling", "silo_discharge", "custom"},
           "the rig: one of the built-in ones, or custom (described by the rig.* keys)");
  s.string("scenario.name", "", "free-text name stored with the results");
  s.choice("scenario.geometry", "plane_strain", {"plane_strain", "axisymmetric", "3d"},
           "plane strain (x, y), axisymmetric about the axis x = 0 (x the radius r, y the axis "
           "z; column_collapse and silo_discharge), or 3d (x, y, z with y up; column_collapse "
           "and custom)");

  positive(s.real("particles.spacing", 0.0025, "initial particle spacing dx", "m"));
  s.real("particles.h_factor", 1.2, "smoothing length over spacing h/dx", "-").min = 1.0;
  s.choice("particles.kernel", "cubic_spline", {"cubic_spline", "wendland_c2"},
           "smoothing kernel (cubic B-spline: thesis eq. 4.8)");

  s.choice("material.model", "drucker_prager", {"drucker_prager", "krieg"},
           "constitutive model: Drucker-Prager (Bui et al. 2008) or Krieg-type (paper C)");
  s.string("material.name", "granular", "material name");
  positive(s.required("material.density", Kind::real, "initial bulk density", "kg/m^3"));
  positive(s.required("material.bulk_modulus", Kind::real, "bulk modulus K", "Pa"));
  positive(s.required("material.shear_modulus", Kind::real, "shear modulus G", "Pa"));
  s.optional("material.friction_angle", Kind::real, "Drucker-Prager friction angle phi", "deg")
      .min = 0.0;
  s.real("material.dilatancy_angle", 0.0, "Drucker-Prager dilatancy angle psi", "deg").min = 0.0;
  s.real("material.cohesion", 0.0, "Drucker-Prager cohesion c", "Pa").min = 0.0;
  s.choice("material.cone", "plane_strain",
           {"plane_strain", "triaxial_compression", "triaxial_extension"},
           "the Drucker-Prager cone that stands for phi and c: matched to Mohr-Coulomb in plane "
           "strain (Bui et al. 2008), or through its triaxial compression or extension meridian");
  s.real("material.mu_i_delta", 0.0,
         "mu(I) rheology: rise of the Drucker-Prager friction coefficient from tan(phi) at high "
         "inertial number, mu2 - mu_s (0: off; needs material.grain_diameter and "
         "material.grain_density)",
         "-")
      .min = 0.0;
  positive(s.real("material.mu_i_i0", 0.279, "mu(I) rheology: the inertial number I0", "-"));
  s.optional("material.a0", Kind::real, "Krieg yield parameter a0", "Pa^2");
  s.optional("material.a1", Kind::real, "Krieg yield parameter a1", "Pa");
  s.optional("material.a2", Kind::real, "Krieg yield parameter a2", "-");
  s.optional("material.curve_strain", Kind::real_list,
             "Krieg loading curve: compressive volumetric strain points (from 0, increasing)", "-");
  s.optional("material.curve_pressure", Kind::real_list,
             "Krieg loading curve: pressure at each strain point", "Pa");
  s.real("material.tension_cutoff", 0.0, "Krieg hydrostatic tension cut-off (>= 0)", "Pa").min =
      0.0;
  s.optional("material.grain_density", Kind::real,
             "density of the grains themselves (the gas phase's solid fraction)", "kg/m^3")
      .min = 0.0;
  s.optional("material.grain_diameter", Kind::real,
             "median grain diameter d50 (the gas phase's Kozeny-Carman permeability)", "m")
      .min = 0.0;
  positive(s.real("material.stiffness_scale", 1.0,
                  "factor on K and G (lengthens the stable time step by 1/sqrt)", "-"));

  s.choice("initial.stress", "geostatic", {"zero", "geostatic"},
           "initial stress: zero, or geostatic sigma_v = -rho g depth, sigma_h = k0 sigma_v");
  s.optional("initial.k0", Kind::real,
             "geostatic k0 (default Jaky's 1 - sin(phi), moved inside the yield cone where it "
             "lies outside; a given k0 outside the cone is refused)",
             "-")
      .min = 0.0;
  s.real("initial.velocity_x", 0.0, "initial velocity of the material, x", "m/s");
  s.real("initial.velocity_y", 0.0, "initial velocity of the material, y", "m/s");
  s.real("initial.velocity_z", 0.0, "initial velocity of the material, z (3d)", "m/s");

  s.real("solver.cfl", 0.2, "Courant number C in dt = C h / (c + |v|max)", "-").min = 0.01;
  s.real("solver.dt", 0.0, "fixed time step (0: the CFL step)", "s").min = 0.0;
  s.real("solver.viscosity_alpha", 0.1, "Monaghan artificial viscosity alpha", "-").min = 0.0;
  s.real("solver.viscosity_beta", 0.0, "Monaghan artificial viscosity beta", "-").min = 0.0;
  s.real("solver.artificial_stress", 0.3, "Gray-Monaghan-Swift artificial stress epsilon", "-")
      .min = 0.0;
  s.real("solver.gravity", 9.81, "gravitational acceleration (downwards)", "m/s^2");
  s.real("solver.incline", 0.0,
         "tilt of the rig about the out-of-plane axis: gravity turned by this angle towards +x "
         "(an inclined floor, downhill towards +x for a positive angle; within +-90)",
         "deg");
  s.integer("solver.min_neighbours", 5,
            "fewest material neighbours within the kernel support for a particle to carry "
            "stress; fewer: a free grain without stress, in rigid contact with walls (0: off)",
            "-")
      .min = 0.0;
  s.real("solver.damping", 0.0, "velocity damping for preparing states at rest", "1/s").min = 0.0;
  s.integer("solver.resort_every", 20, "steps between re-sorting particles by cell", "-").min = 1.0;
  s.real("solver.min_density", 0.8,
         "density floor over the material's density (a separating grain does not grow looser)", "-")
      .min = 0.0;
  s.real("solver.neighbour_skin", 0.5,
         "Verlet skin of the neighbour candidate lists over the spacing (0: search every step)",
         "-")
      .min = 0.0;
  auto& threads = s.integer("solver.threads", 0, "OpenMP threads (0: the OpenMP default)", "-");
  threads.min = 0.0;
  threads.max = 1024.0;  // beyond any machine; 10^5 threads crashed in the OpenMP runtime
  s.real("walls.depth", 0.0,
         "depth of the rig between its front and back faces, whose friction acts on the "
         "material (0: no faces, pure plane strain)",
         "m")
      .min = 0.0;
  s.real("walls.side_friction", 0.0,
         "Coulomb friction coefficient of the material on the front and back faces", "-")
      .min = 0.0;
  s.boolean("gas.enabled", false,
            "the air in the pores: a Darcy pressure on a grid whose gradient acts on the "
            "material (needs material.grain_density and material.grain_diameter)");
  positive(s.real("gas.viscosity", 1.8e-5, "dynamic viscosity of the gas (air at 20 C)", "Pa s"));
  s.integer("gas.every", 10, "steps between solves of the gas pressure", "-").min = 1.0;
  s.real("gas.cell", 0.0, "cell size of the gas pressure grid (0: twice particles.spacing)", "m")
      .min = 0.0;
  for (const auto& [key, text] :
       {std::pair{"gas.x_min",
                  "the gas grid's box: its lowest x (unset: the domain's; "
                  "die_filling: the die and a shoe width either side of it)"},
        std::pair{"gas.x_max", "the gas grid's box: its highest x (unset as gas.x_min)"},
        std::pair{"gas.y_min",
                  "the gas grid's box: its lowest y (unset: the domain's; "
                  "die_filling: below the die's floor)"},
        std::pair{"gas.y_max",
                  "the gas grid's box: its highest y (unset: the domain's; "
                  "die_filling: the middle of the shoe's head space)"},
        std::pair{"gas.z_min", "3d: the gas grid's lowest z (needed with gas.enabled in 3d)"},
        std::pair{"gas.z_max", "3d: the gas grid's highest z (needed with gas.enabled in 3d)"}})
    s.optional(key, Kind::real, text, "m");
  s.real("walls.friction", 0.6, "Coulomb friction coefficient between material and walls", "-")
      .min = 0.0;

  positive(s.required("time.end", Kind::real, "simulated time to run to", "s"));

  positive(s.real("column.width", 0.1, "column width L (against the back wall at x = 0)", "m"));
  positive(s.real("column.height", 0.05, "column height H (aspect ratio a = H/L)", "m"));
  positive(s.real("column.floor_length", 0.6, "length of the floor from the back wall", "m"));
  s.choice("column.symmetry", "full", {"full", "quarter"},
           "3d: the whole cylinder, or the quarter x, z > 0 between two frictionless symmetry "
           "planes (a quarter of the work; the same flow while it stays symmetric)");

  positive(s.real("die.shoe_width", 0.05, "fill shoe inner width", "m"));
  positive(s.real("die.shoe_height", 0.055, "fill shoe inner height", "m"));
  positive(s.real("die.fill_height", 0.03, "height of material in the shoe", "m"));
  positive(s.real("die.die_width", 0.02, "die cavity width", "m"));
  positive(s.real("die.die_depth", 0.024, "die cavity depth", "m"));
  s.real("die.gap", 0.005,
         "distance from the shoe's front wall to the die edge at rest, and from its back wall "
         "to the far edge when it stops",
         "m")
      .min = 0.0;
  positive(s.real("die.shoe_speed", 0.1, "shoe speed", "m/s"));
  positive(s.real("die.shoe_acceleration", 2.0, "shoe acceleration and deceleration", "m/s^2"));
  s.integer("die.passes", 1, "1: forward only, 2: forward and back", "-").min = 1.0;
  s.real("die.dwell", 0.05, "rest between the forward and the backward pass", "s").min = 0.0;

  positive(s.real("silo.width", 0.2, "silo inner width", "m"));
  positive(s.real("silo.fill_height", 0.25, "fill height", "m"));
  positive(s.real("silo.wall_height", 0.3, "height of the silo walls", "m"));
  positive(s.real("silo.outlet_width", 0.02, "width of the central slot", "m"));
  s.optional("silo.hopper_angle", Kind::real,
             "a hopper: its walls' angle from the vertical, rising from the slot's (orifice's) "
             "edges to the silo walls (unset: a flat bottom)",
             "deg")
      .min = 0.0;
  s.optional("silo.gate_open", Kind::real,
             "a gate closes the slot until this time, when it is removed (unset: no gate, the "
             "slot is open from the start)",
             "s")
      .min = 0.0;

  s.optional("rig.domain", Kind::real_list,
             "custom rig: the box [x_min, x_max, y_min, y_max] a particle leaving ends the run "
             "(needed)",
             "m")
      .list_size = 4;
  s.optional("rig.domain_z", Kind::real_list,
             "custom 3d rig: the domain's [z_min, z_max] (needed in 3d)", "m")
      .list_size = 2;
  s.optional("rig.gauge", Kind::real_list,
             "custom rig: a box [x_min, x_max, y_min, y_max] whose fill ratio the time series "
             "reports",
             "m")
      .list_size = 4;
  s.optional("rig.gauge_z", Kind::real_list, "custom 3d rig: the gauge's [z_min, z_max]", "m")
      .list_size = 2;
  {
    config::Schema block;
    block.optional("box", Kind::real_list, "a rectangle [x_min, y_min, x_max, y_max]", "m")
        .list_size = 4;
    block.optional("polygon", Kind::real_list, "a polygon x0, y0, x1, y1, ... (3 corners or more)",
                   "m");
    block.optional("cuboid", Kind::real_list,
                   "3d: a box [x_min, y_min, z_min, x_max, y_max, z_max]", "m")
        .list_size = 6;
    block.optional("cylinder", Kind::real_list,
                   "3d: a vertical cylinder [centre_x, centre_z, radius, y_min, y_max]", "m")
        .list_size = 5;
    block.boolean("clip_to_walls", false,
                  "3d: drop the block's particles behind or within dx/2 of a wall instead of "
                  "refusing the overlap (a cylinder of material filling a cone)");
    block.optional("velocity", Kind::real_list,
                   "initial velocity [vx, vy] (3d: [vx, vy, vz]; default initial.*)", "m/s");
    block.optional("stress", Kind::string,
                   "initial stress: zero, or geostatic from the block's top (default "
                   "initial.stress)")
        .choices = {"zero", "geostatic"};
    s.tables("rig.blocks", std::move(block),
             "custom rig: blocks of material on the lattice of particles.spacing, each a box or a "
             "polygon");
    config::Schema wall;
    wall.string("name", "", "name in the time series' load columns (default wall N)");
    wall.optional("points", Kind::real_list,
                  "2-D: polyline x0, y0, x1, y1, ...; the material lies on its left", "m");
    wall.optional("shape", Kind::string,
                  "3d: plane (point, normal), box (min, max, inside: the material inside or "
                  "around a solid block), cylinder (axis, radius, y_range, inside), cone (axis, "
                  "radius at y_range's start, half_angle: a hopper) or mesh (file, scale, "
                  "offset, inside: a closed triangle mesh)")
        .choices = {"plane", "box", "cylinder", "cone", "mesh"};
    wall.optional("point", Kind::real_list, "3d plane: a point on it", "m").list_size = 3;
    wall.optional("normal", Kind::real_list, "3d plane: its normal towards the material", "-")
        .list_size = 3;
    wall.optional("min", Kind::real_list, "3d box: corner [x, y, z] of the smallest values", "m")
        .list_size = 3;
    wall.optional("max", Kind::real_list, "3d box: corner [x, y, z] of the largest values", "m")
        .list_size = 3;
    wall.optional("axis", Kind::real_list,
                  "3d cylinder, cone: [centre_x, centre_z] of the vertical axis", "m")
        .list_size = 2;
    wall.optional("radius", Kind::real, "3d cylinder; cone: at y_range's start", "m").min = 0.0;
    wall.optional("y_range", Kind::real_list, "3d cylinder, cone: [y_min, y_max]", "m")
        .list_size = 2;
    wall.optional("half_angle", Kind::real, "3d cone: angle from the vertical", "deg").min = 0.0;
    wall.optional("inside", Kind::boolean,
                  "3d box, cylinder: the material inside (the default; false: around a solid "
                  "block or a post); mesh: "
                  "the material inside the closed surface, the solid around it (default false: "
                  "the mesh is the solid, the material outside)");
    wall.optional("file", Kind::string,
                  "3d mesh: STL file (ASCII or binary) of a closed surface, relative to the "
                  "scenario file's folder");
    positive(wall.optional("scale", Kind::real,
                           "3d mesh: factor on the file's coordinates (default 1; 0.001 for mm)",
                           "-"));
    wall.optional("offset", Kind::real_list,
                  "3d mesh: [x, y, z] added to the file's coordinates after scaling (default 0)",
                  "m")
        .list_size = 3;
    wall.optional("friction", Kind::real, "Coulomb coefficient (default walls.friction)", "-")
        .min = 0.0;
    wall.boolean("acts_beyond_ends", true,
                 "false for a wall whose ends rest on another surface (a shoe on a plate)");
    wall.optional("removed_at", Kind::real, "a gate: removed at this time", "s").min = 0.0;
    wall.optional("direction", Kind::real_list,
                  "direction of motion [dx, dy] (3d: [dx, dy, dz]; unit on use; default +x)", "-");
    wall.optional("pass_start", Kind::real_list, "start time of each pass of the motion", "s");
    wall.optional("pass_distance", Kind::real_list, "signed distance of each pass", "m");
    wall.optional("pass_speed", Kind::real_list, "top speed of each pass (> 0)", "m/s");
    wall.optional("pass_acceleration", Kind::real_list, "acceleration of each pass (> 0)",
                  "m/s^2");
    s.tables("rig.walls", std::move(wall),
             "custom rig: rigid walls (polylines; 3d: shapes), fixed or moving by trapezoidal "
             "passes");
    config::Schema outlet;
    outlet.optional("box", Kind::real_list,
                    "[x_min, x_max, y_max]: particles in x_min < x < x_max below y_max leave", "m")
        .list_size = 3;
    outlet.optional("cuboid", Kind::real_list,
                    "3d: [x_min, y_min, z_min, x_max, y_max, z_max]: particles inside leave", "m")
        .list_size = 6;
    s.tables("rig.outlets", std::move(outlet), "custom rig: outlets (discharged mass)");
  }

  auto& out = s.required("output.file", Kind::string, "HDF5 result file");
  out.cli_alias = "-o,--output";
  s.integer("output.snapshot_every", 0, "snapshot every N steps (0: off)", "-").min = 0.0;
  s.real("output.snapshot_interval", 0.01, "snapshot every this much simulated time (0: off)", "s")
      .min = 0.0;
  s.string("output.series", "", "CSV time series (default: the output file with .csv)");
  s.integer("output.series_every", 20, "time-series row every N steps", "-").min = 1.0;
  s.optional("output.flow_window", Kind::real_list,
             "[t0, t1]: the mean discharge rate over this window, in the summary and the "
             "result file's attributes",
             "s")
      .list_size = 2;
  s.optional("restart.file", Kind::string, "continue from a snapshot of this result file");
  s.integer("restart.snapshot", -1, "snapshot index to restart from (-1: the last)", "-");
  s.boolean("restart.resume", false,
            "continue output.file from its last snapshot (a killed or interrupted run with the "
            "same configuration); without the file, start it");
  return s;
}

bool is_physics_key(const std::string& key) {
  return key.rfind("output.", 0) != 0 && key.rfind("restart.", 0) != 0 && key != "time.end" &&
         key != "solver.threads" && key != "solver.neighbour_skin" && key != "scenario.name";
}

namespace {

// A rectangular block of particles on the lattice dx, the first ones dx/2 from (x0, y0).
// Each particle's mass is ρ₀ dx² per metre of depth, or in axisymmetry the ring's
// 2π r ρ₀ dx².
double lattice_mass(const Material& m, double dx, double x, Geometry geometry) {
  return m.density * dx * dx * (geometry == Geometry::axisymmetric ? 2.0 * std::numbers::pi * x : 1.0);
}

// The whole spacings in a length: a length within a thousandth of a spacing of a whole
// number of them holds that number, so that a spacing written to seven digits (0.001666667
// for a 50 mm column 30 particles across) does not lose a row, as a plain floor did (29
// across: a column 3.3 % narrower than given), and as the centre-inside rule of the
// custom blocks and of 3-D never did.
long lattice_count(double length, double dx) {
  return static_cast<long>(std::floor(length / dx + 1e-3));
}

void fill_block(Particles& p, double x0, double y0, double w, double h, double dx,
                const Material& m, Geometry geometry) {
  const long nx = lattice_count(w, dx), ny = lattice_count(h, dx);
  for (long j = 0; j < ny; ++j)
    for (long i = 0; i < nx; ++i) {
      const double x = x0 + (static_cast<double>(i) + 0.5) * dx;
      p.add(x, y0 + (static_cast<double>(j) + 0.5) * dx, lattice_mass(m, dx, x, geometry),
            m.density, 0, static_cast<std::int64_t>(p.size()));
    }
}

// More time steps than any machine takes (a billion steps of the smallest scenario are
// weeks): see build_scenario.
constexpr double kMaxSteps = 1e9;

// Far more particles than one machine can step is a slip in particles.spacing or in a
// size (millimetres for metres), not a run to start: filling would exhaust the memory.
constexpr double kMaxParticles = 2e7;

void check_particle_count(const Config& c, const std::string& size_key, double w, double h,
                          double dx) {
  const double n =
      static_cast<double>(lattice_count(w, dx)) * static_cast<double>(lattice_count(h, dx));
  if (n > kMaxParticles) {
    c.fail("particles.spacing", "would fill " + size_key + " with " + number(n) +
                                    " particles, more than " + number(kMaxParticles) +
                                    " (are the lengths in metres?)");
  }
}

// Walls are lined with particles found on the lattice dx over each wall's bounding box: a
// box of kilometres would take hours before the first step.
constexpr double kMaxWallLattice = 1e8;

void check_wall_extent(const Config& c, const Scenario& s) {
  const double dx = s.setup.params.spacing;
  for (const Wall& w : s.setup.walls) {
    Eigen::Vector2d lo = w.points.front(), hi = w.points.front();
    for (const auto& q : w.points) {
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
    const Eigen::Vector2d size = hi - lo;
    const double sites = (size.x() / dx + 8) * (size.y() / dx + 8);
    if (sites > kMaxWallLattice) {
      c.fail("particles.spacing", "the wall '" + w.name + "' spans " + number(size.x()) + " x " +
                                      number(size.y()) + " m, " + number(sites) +
                                      " lattice sites to line with wall particles, more than " +
                                      number(kMaxWallLattice) + " (are the lengths in metres?)");
    }
  }
}

double gas_cell(const Config& c, double dx) {
  const double cell = c.real("gas.cell");
  return cell > 0.0 ? cell : 2.0 * dx;
}

// The gas grid of a run: `box` unless the gas.* keys give its sides; in 3-D gas.z_min and
// gas.z_max are needed (the domain's depth is rarely where the air is at rest).
GasParams gas_params(const Config& c, const Domain& box, double dx, bool three_d) {
  GasParams g;
  g.enabled = true;
  g.viscosity = c.real("gas.viscosity");
  g.every = static_cast<int>(c.integer("gas.every"));
  g.cell = gas_cell(c, dx);
  g.x_min = c.has("gas.x_min") ? c.real("gas.x_min") : box.x_min;
  g.x_max = c.has("gas.x_max") ? c.real("gas.x_max") : box.x_max;
  g.y_min = c.has("gas.y_min") ? c.real("gas.y_min") : box.y_min;
  g.y_max = c.has("gas.y_max") ? c.real("gas.y_max") : box.y_max;
  if (!(g.x_min < g.x_max))
    c.fail(c.has("gas.x_max") ? "gas.x_max" : "gas.x_min", "must be above gas.x_min");
  if (!(g.y_min < g.y_max))
    c.fail(c.has("gas.y_max") ? "gas.y_max" : "gas.y_min", "must be above gas.y_min");
  double cells = (g.x_max - g.x_min) * (g.y_max - g.y_min) / (g.cell * g.cell);
  if (three_d) {
    for (const char* key : {"gas.z_min", "gas.z_max"})
      if (!c.has(key))
        c.fail(key, "a 3d gas grid needs its depth: gas.z_min and gas.z_max");
    g.z_min = c.real("gas.z_min");
    g.z_max = c.real("gas.z_max");
    if (!(g.z_min < g.z_max))
      c.fail("gas.z_max", "must be above gas.z_min");
    cells *= (g.z_max - g.z_min) / g.cell;
  }
  if (cells > 1e6)
    c.fail("gas.cell", "gives " + number(cells) + " gas cells, more than 1e6");
  return g;
}

Wall wall(std::string name, std::vector<Eigen::Vector2d> points, double friction) {
  Wall w;
  w.name = std::move(name);
  w.points = std::move(points);
  w.friction = friction;
  return w;
}

// Whether particle i of p lies behind wall w or closer to it than `margin`.
bool against_wall(const Wall& w, const Particles& p, std::size_t i, double margin) {
  const auto pr = polyline_proximity(w.points, {p.x[i], p.y[i]});
  return (pr.covered && !pr.material_side) || pr.distance < margin;
}

// Removes the particles behind a wall or within Δx/2 of it (the fill of a rectangle
// that a hopper's sloping walls cut).
void drop_behind_walls(Particles& p, const std::vector<Wall>& walls, double dx) {
  std::vector<std::uint8_t> keep(p.size(), 1);
  for (const Wall& w : walls)
    for (std::size_t i = 0; i < p.size(); ++i)
      if (against_wall(w, p, i, 0.5 * dx))
        keep[i] = 0;
  p.compact(keep);
  for (std::size_t i = 0; i < p.size(); ++i)
    p.id[i] = static_cast<std::int64_t>(i);
}

// Material placed behind or on a wall is a configuration error on `key` of `c` (the
// scenario's, or a custom rig's block table).
void check_overlap(const Config& c, const std::vector<Wall>& walls, const Particles& p, double dx,
                   const std::string& key) {
  for (const Wall& w : walls)
    for (std::size_t i = 0; i < p.size(); ++i)
      if (against_wall(w, p, i, 0.25 * dx)) {
        std::ostringstream msg;
        msg << "material overlaps the wall '" << w.name << "' at (" << p.x[i] << ", " << p.y[i]
            << ") m";
        c.fail(key, msg.str());
      }
}

// σ_yy = −ρ g_n depth (g_n the component of gravity normal to the floor), σ_xx = σ_zz =
// K₀ σ_yy, with K₀ from initial.k0 or default_k0 (material.h); a state outside the yield
// surface is refused.
void set_geostatic(const Config& c, const Material& m, double surface, double g_normal,
                   Particles& p) {
  const K0Range range = admissible_k0(m);
  const bool given = c.has("initial.k0");
  const double k0 = given ? c.real("initial.k0") : default_k0(m);
  const auto* krieg = std::get_if<Krieg>(&m.model);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double sv = -m.density * g_normal * (surface - p.y[i]);
    const Stress st{k0 * sv, sv, 0.0, k0 * sv};
    if (!admits(m, st)) {
      std::ostringstream msg;
      msg << "k0 = " << k0 << " puts the geostatic stress outside the material's yield surface"
          << " (at depth " << surface - p.y[i] << " m); without cohesion it admits k0 from "
          << range.min << " to " << range.max << " (friction angle " << friction_angle_deg(m)
          << " deg)";
      c.fail(given ? "initial.k0" : "initial.stress", msg.str());
    }
    p.syy[i] = sv;
    p.sxx[i] = p.szz[i] = k0 * sv;
    if (krieg) {
      // The Krieg pressure is a function of volumetric strain: start on the curve.
      const double pressure = -(p.sxx[i] + p.syy[i] + p.szz[i]) / 3.0;
      p.volumetric_strain[i] = p.volumetric_strain_min[i] =
          -krieg_loading_strain(*krieg, m.elastic, pressure);
    }
  }
}

// Even-odd rule: whether (x, y) lies inside the polygon.
bool inside_polygon(const std::vector<Eigen::Vector2d>& poly, double x, double y) {
  bool in = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Eigen::Vector2d& a = poly[i];
    const Eigen::Vector2d& b = poly[j];
    if ((a.y() > y) != (b.y() > y) && x < (b.x() - a.x()) * (y - a.y()) / (b.y() - a.y()) + a.x())
      in = !in;
  }
  return in;
}

// The points of a flat list x0, y0, x1, y1, ... of the table's `key`.
std::vector<Eigen::Vector2d> points_of(const Config& t, const std::string& key,
                                       std::size_t min_points) {
  const std::vector<double>& v = t.reals(key);
  if (v.size() % 2 != 0 || v.size() < 2 * min_points)
    t.fail(key, "needs pairs x, y of at least " + std::to_string(min_points) + " points");
  std::vector<Eigen::Vector2d> out;
  for (std::size_t k = 0; k < v.size(); k += 2)
    out.emplace_back(v[k], v[k + 1]);
  return out;
}

// The box of rig.gauge (its capacity is the caller's: an area in 2-D, a ring in
// axisymmetry, a volume in 3-D).
Gauge gauge_box(const Config& c) {
  const std::vector<double>& g = c.reals("rig.gauge");
  if (!(g[0] < g[1] && g[2] < g[3]))
    c.fail("rig.gauge", "needs x_min < x_max and y_min < y_max");
  Gauge box;
  box.active = true;
  box.x_min = g[0];
  box.x_max = g[1];
  box.y_min = g[2];
  box.y_max = g[3];
  return box;
}

// The motion of a wall of a custom rig (walls.h): passes from the pass_* keys along
// `direction` (2 components in 2-D, 3 in 3-D; default +x), none without them.
template <class Vector>
BasicWallMotion<Vector> motion_of(const Config& t) {
  BasicWallMotion<Vector> motion;
  const char* pass_keys[] = {"pass_start", "pass_distance", "pass_speed", "pass_acceleration"};
  const bool moving = t.has("pass_distance");
  for (const char* key : pass_keys)
    if (t.has(key) != moving)
      t.fail(key, "the motion needs pass_start, pass_distance, pass_speed and "
                  "pass_acceleration, one entry per pass");
  if (!moving) {
    if (t.has("direction"))
      t.fail("direction", "a direction of motion without passes (pass_distance ...)");
    return motion;
  }
  const std::size_t n = t.reals("pass_distance").size();
  for (const char* key : pass_keys)
    if (t.reals(key).size() != n)
      t.fail(key, "needs one entry per pass (" + std::to_string(n) + ")");
  Vector u = Vector::UnitX();
  if (t.has("direction")) {
    const std::vector<double>& dir = t.reals("direction");
    if (dir.size() != static_cast<std::size_t>(u.size()))
      t.fail("direction", "needs " + std::to_string(u.size()) + " components in a " +
                              (u.size() == 3 ? "3d" : "2-D") + " rig");
    for (Eigen::Index a = 0; a < u.size(); ++a)
      u[a] = dir[static_cast<std::size_t>(a)];
  }
  if (!(u.norm() > 0.0))
    t.fail("direction", "must not be zero");
  motion.direction = u.normalized();
  for (std::size_t q = 0; q < n; ++q) {
    MotionPass pass{t.reals("pass_start")[q], t.reals("pass_distance")[q],
                    t.reals("pass_speed")[q], t.reals("pass_acceleration")[q]};
    if (!(pass.speed > 0.0))
      t.fail("pass_speed", "every speed must be > 0");
    if (!(pass.acceleration > 0.0))
      t.fail("pass_acceleration", "every acceleration must be > 0");
    motion.passes.push_back(pass);
  }
  return motion;
}

// A custom rig (scenario.type = "custom"): the rig.* keys' blocks of material, walls,
// outlets, gauge and domain. Each block is filled on the one lattice of the spacing
// (particle centres at (i + ½) dx, (j + ½) dx from the origin), so that blocks side by
// side pack as one; its velocity and stress are its own or the initial.* keys'.
void build_rig(const Config& c, Scenario& s, const Material& m, double g_normal) {
  const SolverParams& sp = s.setup.params;
  const double dx = sp.spacing, mu = c.real("walls.friction");
  const bool ring = sp.geometry == Geometry::axisymmetric;
  if (!c.has("rig.domain"))
    c.fail("scenario.type", "a custom rig needs rig.domain");
  const std::vector<double>& d = c.reals("rig.domain");
  if (!(d[0] < d[1] && d[2] < d[3]))
    c.fail("rig.domain", "needs x_min < x_max and y_min < y_max");
  s.setup.domain = {d[0], d[1], d[2], d[3]};
  for (const char* key : {"rig.domain_z", "rig.gauge_z"})
    if (c.has(key))
      c.fail(key, "a 3d key in a 2-D scenario (scenario.geometry)");
  const config::Tables& walls = c.tables("rig.walls");
  for (std::size_t k = 0; k < walls.size(); ++k) {
    const Config& t = *walls[k];
    for (const char* key : {"shape", "point", "normal", "min", "max", "axis", "radius", "y_range",
                            "half_angle", "inside", "file", "scale", "offset"})
      if (t.has(key))
        t.fail(key, "a 3d key in a 2-D scenario (scenario.geometry)");
    if (!t.has("points"))
      t.fail("points", "a wall of a 2-D rig needs its polyline");
    Wall w = wall(t.string("name").empty() ? "wall " + std::to_string(k + 1) : t.string("name"),
                  points_of(t, "points", 2), t.has("friction") ? t.real("friction") : mu);
    for (std::size_t q = 1; q < w.points.size(); ++q)
      if ((w.points[q] - w.points[q - 1]).norm() < 1e-12)
        t.fail("points", "has two equal points in a row");
    w.acts_beyond_ends = t.boolean("acts_beyond_ends");
    if (t.has("removed_at")) {
      w.removed_at = t.real("removed_at");
      if (c.boolean("gas.enabled"))
        t.fail("removed_at", "a gate is not supported with gas.enabled");
    }
    w.motion = motion_of<Eigen::Vector2d>(t);
    s.setup.walls.push_back(std::move(w));
  }
  for (const auto& t : c.tables("rig.outlets")) {
    if (t->has("cuboid"))
      t->fail("cuboid", "a 3d key in a 2-D scenario (scenario.geometry)");
    if (!t->has("box"))
      t->fail("box", "an outlet of a 2-D rig needs its box");
    const std::vector<double>& b = t->reals("box");
    if (!(b[0] < b[1]))
      t->fail("box", "needs x_min < x_max");
    s.setup.outlets.push_back({b[0], b[1], b[2]});
  }
  const config::Tables& blocks = c.tables("rig.blocks");
  if (blocks.empty())
    c.fail("scenario.type", "a custom rig needs at least one [[rig.blocks]] of material");
  for (const auto& tp : blocks) {
    const Config& t = *tp;
    for (const char* key : {"cuboid", "cylinder"})
      if (t.has(key))
        t.fail(key, "a 3d key in a 2-D scenario (scenario.geometry)");
    if (t.boolean("clip_to_walls"))
      t.fail("clip_to_walls", "a 3d key in a 2-D scenario (scenario.geometry)");
    if (t.has("velocity") && t.reals("velocity").size() != 2)
      t.fail("velocity", "needs [vx, vy] in 2-D");
    if (t.has("box") == t.has("polygon"))
      t.fail(t.has("box") ? "box" : "polygon", "give either box or polygon");
    std::vector<Eigen::Vector2d> poly;
    if (t.has("box")) {
      const std::vector<double>& b = t.reals("box");
      if (!(b[0] < b[2] && b[1] < b[3]))
        t.fail("box", "needs x_min < x_max and y_min < y_max");
      poly = {{b[0], b[1]}, {b[2], b[1]}, {b[2], b[3]}, {b[0], b[3]}};
    } else {
      poly = points_of(t, "polygon", 3);
    }
    const std::string key = t.has("box") ? "box" : "polygon";
    Eigen::Vector2d lo = poly[0], hi = poly[0];
    for (const auto& q : poly) {
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
    if (ring && lo.x() < 0.0)
      t.fail(key, "crosses the axis x = 0 of an axisymmetric model");
    if ((hi.x() - lo.x()) / dx * (hi.y() - lo.y()) / dx > kMaxParticles)
      t.fail(key, "would hold more than " + number(kMaxParticles) +
                      " particles (are the lengths in metres?)");
    Particles p;
    const auto i0 = static_cast<long>(std::floor(lo.x() / dx)), i1 = static_cast<long>(std::ceil(hi.x() / dx));
    const auto j0 = static_cast<long>(std::floor(lo.y() / dx)), j1 = static_cast<long>(std::ceil(hi.y() / dx));
    for (long j = j0; j <= j1; ++j)
      for (long i = i0; i <= i1; ++i) {
        const double x = (static_cast<double>(i) + 0.5) * dx, y = (static_cast<double>(j) + 0.5) * dx;
        if (!inside_polygon(poly, x, y))
          continue;
        p.add(x, y, lattice_mass(m, dx, x, sp.geometry), m.density, 0, 0);
      }
    if (p.size() == 0)
      t.fail(key, "holds no particle of the spacing " + number(dx) + " m");
    check_overlap(t, s.setup.walls, p, dx, key);
    const std::vector<double> v =
        t.has("velocity") ? t.reals("velocity")
                          : std::vector<double>{c.real("initial.velocity_x"), c.real("initial.velocity_y")};
    p.vx.assign(p.size(), v[0]);
    p.vy.assign(p.size(), v[1]);
    const std::string stress = t.has("stress") ? t.string("stress") : c.string("initial.stress");
    if (stress == "geostatic")
      set_geostatic(c, m, hi.y(), g_normal, p);
    s.particles.append(p);
  }
  for (std::size_t i = 0; i < s.particles.size(); ++i)
    s.particles.id[i] = static_cast<std::int64_t>(i);
  if (c.has("rig.gauge")) {
    s.gauge = gauge_box(c);
    const Gauge& g = s.gauge;
    const double area =
        ring ? std::numbers::pi * (g.x_max * g.x_max - g.x_min * g.x_min) : g.x_max - g.x_min;
    s.gauge.capacity_mass = m.density * area * (g.y_max - g.y_min);
  }
}

// The particles of a 3-D block on the lattice of the spacing (centres at (i + ½) dx in
// each axis), each of mass ρ₀ dx³, those for which inside(x, y, z) holds within the box
// [lo, hi].
template <class Inside>
Particles fill_3d(const Config& t, const std::string& key, const Material& m, double dx,
                  const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, Inside&& inside) {
  const Eigen::Vector3d size = hi - lo;
  if (size.x() / dx * size.y() / dx * size.z() / dx > kMaxParticles)
    t.fail(key, "would hold more than " + number(kMaxParticles) +
                    " particles (are the lengths in metres?)");
  Particles p;
  p.dim = 3;
  auto first = [&](double v) { return static_cast<long>(std::floor(v / dx)); };
  auto last = [&](double v) { return static_cast<long>(std::ceil(v / dx)); };
  for (long k = first(lo.z()); k <= last(hi.z()); ++k)
    for (long j = first(lo.y()); j <= last(hi.y()); ++j)
      for (long i = first(lo.x()); i <= last(hi.x()); ++i) {
        const double x = (static_cast<double>(i) + 0.5) * dx;
        const double y = (static_cast<double>(j) + 0.5) * dx;
        const double z = (static_cast<double>(k) + 0.5) * dx;
        if (x > lo.x() && x < hi.x() && y > lo.y() && y < hi.y() && z > lo.z() && z < hi.z() &&
            inside(x, y, z))
          p.add(x, y, z, m.density * dx * dx * dx, m.density, 0, 0);
      }
  if (p.size() == 0)
    t.fail(key, "holds no particle of the spacing " + number(dx) + " m");
  return p;
}

// A vertical cylinder [centre_x, centre_z, radius, y_min, y_max] of material.
Particles fill_cylinder(const Config& t, const std::string& key, const Material& m, double dx,
                        const std::vector<double>& cyl) {
  const double cx = cyl[0], cz = cyl[1], r = cyl[2];
  if (!(r > 0.0 && cyl[3] < cyl[4]))
    t.fail(key, "needs radius > 0 and y_min < y_max");
  return fill_3d(t, key, m, dx, {cx - r, cyl[3], cz - r}, {cx + r, cyl[4], cz + r},
                 [&](double x, double, double z) {
                   return (x - cx) * (x - cx) + (z - cz) * (z - cz) < r * r;
                 });
}

// Material behind or within Δx/4 of a 3-D wall is a configuration error on `key`.
void check_overlap_3d(const Config& c, const std::vector<Wall3>& walls, const Particles& p,
                      double dx, const std::string& key) {
  for (const Wall3& w : walls)
    for (std::size_t i = 0; i < p.size(); ++i)
      if (surface_distance(w, {p.x[i], p.y[i], p.z[i]}).distance < 0.25 * dx) {
        std::ostringstream msg;
        msg << "material overlaps the wall '" << w.name << "' at (" << p.x[i] << ", " << p.y[i]
            << ", " << p.z[i] << ") m";
        c.fail(key, msg.str());
      }
}

Eigen::Vector3d vector3(const Config& t, const std::string& key) {
  const std::vector<double>& v = t.reals(key);
  return {v[0], v[1], v[2]};
}

// A mesh wall's closed surface: the STL file (relative to `folder`, the scenario file's,
// when relative; the current directory without one), scaled and offset.
std::shared_ptr<const MeshSurface> mesh_of(const Config& t, const std::filesystem::path& folder) {
  std::filesystem::path file = t.string("file");
  if (file.is_relative())
    file = folder / file;
  TriangleMesh mesh;
  try {
    mesh = read_stl(file);
  } catch (const std::runtime_error& e) {
    t.fail("file", e.what());
  }
  // Closed in the file's own coordinates, where its defects are looked for.
  if (const MeshDefects defects = find_defects(mesh); !defects.closed())
    t.fail("file", file.string() + ": the mesh is not closed: " + defects.describe() +
                       " in the file's coordinates");
  const double scale = t.has("scale") ? t.real("scale") : 1.0;
  const Eigen::Vector3d offset = t.has("offset") ? vector3(t, "offset") : Eigen::Vector3d::Zero();
  for (Eigen::Vector3d& v : mesh.vertices)
    v = scale * v + offset;
  try {
    return std::make_shared<const MeshSurface>(std::move(mesh));
  } catch (const std::runtime_error& e) {
    t.fail("file", file.string() + ": " + e.what());
  }
}

// A wall of a custom 3-D rig from its table.
Wall3 wall_3d(const Config& t, std::size_t k, double mu, const std::filesystem::path& folder) {
  Wall3 w;
  w.name = t.string("name").empty() ? "wall " + std::to_string(k + 1) : t.string("name");
  w.friction = t.has("friction") ? t.real("friction") : mu;
  if (t.has("points"))
    t.fail("points", "a polyline is a 2-D wall; a 3d wall has a shape");
  if (!t.has("shape"))
    t.fail("shape", "a wall of a 3d rig needs its shape (plane, box, cylinder, cone or mesh)");
  auto need = [&](const char* key) {
    if (!t.has(key))
      t.fail("shape", "a " + t.string("shape") + " needs " + key);
  };
  const std::string shape = t.string("shape");
  if (shape != "mesh")
    for (const char* key : {"file", "scale", "offset"})
      if (t.has(key))
        t.fail(key, "a key of a mesh wall (shape = \"mesh\")");
  if (shape == "mesh") {
    need("file");
    w.shape = Wall3::Shape::mesh;
    w.mesh = mesh_of(t, folder);
    w.material_inside = t.has("inside") && t.boolean("inside");
  } else if (shape == "plane") {
    need("point");
    need("normal");
    w.shape = Wall3::Shape::plane;
    w.point = vector3(t, "point");
    const Eigen::Vector3d n = vector3(t, "normal");
    if (!(n.norm() > 0.0))
      t.fail("normal", "must not be zero");
    w.normal = n.normalized();
  } else if (shape == "box") {
    need("min");
    need("max");
    w.shape = Wall3::Shape::box;
    w.min = vector3(t, "min");
    w.max = vector3(t, "max");
    w.material_inside = !t.has("inside") || t.boolean("inside");
    if (!(w.min.array() < w.max.array()).all())
      t.fail("max", "needs every coordinate above min's");
  } else {
    need("axis");
    need("radius");
    need("y_range");
    w.shape = shape == "cone" ? Wall3::Shape::cone : Wall3::Shape::cylinder;
    w.centre_x = t.reals("axis")[0];
    w.centre_z = t.reals("axis")[1];
    w.radius = t.real("radius");
    w.y_min = t.reals("y_range")[0];
    w.y_max = t.reals("y_range")[1];
    if (!(w.y_min < w.y_max))
      t.fail("y_range", "needs y_min < y_max");
    w.material_inside = !t.has("inside") || t.boolean("inside");
    if (shape == "cone") {
      need("half_angle");
      w.half_angle_deg = t.real("half_angle");
      if (!(w.half_angle_deg > 0.0 && w.half_angle_deg < 90.0))
        t.fail("half_angle", "give an angle from the vertical between 0 and 90 degrees");
      if (!w.material_inside)
        t.fail("inside", "a cone holds the material inside");
    } else if (!(w.radius > 0.0)) {
      t.fail("radius", "must be > 0");
    }
  }
  if (t.has("removed_at"))
    w.removed_at = t.real("removed_at");
  w.motion = motion_of<Eigen::Vector3d>(t);
  return w;
}

// A 3-D scenario: the column collapse (a cylinder of radius column.width and height
// column.height on a floor, released at once: Lube et al. 2004, paper C) or a custom
// rig of cuboid and cylinder blocks and plane, box, cylinder, cone and mesh walls.
void build_3d(const Config& c, Scenario& s, const Material& m, double g_normal) {
  const double dx = s.setup.params.spacing, mu = c.real("walls.friction");
  const std::vector<double> v0{c.real("initial.velocity_x"), c.real("initial.velocity_y"),
                               c.real("initial.velocity_z")};
  Particles all;
  all.dim = 3;
  auto add_block = [&](Particles p, const Config& t, const std::string& key,
                       const std::vector<double>& v, const std::string& stress, bool clip) {
    if (clip) {
      std::vector<std::uint8_t> keep(p.size(), 1);
      for (const Wall3& w : s.setup.walls_3d)
        for (std::size_t i = 0; i < p.size(); ++i)
          if (surface_distance(w, {p.x[i], p.y[i], p.z[i]}).distance < 0.5 * dx)
            keep[i] = 0;
      p.compact(keep);
      if (p.size() == 0)
        t.fail(key, "lies behind the walls entirely (clip_to_walls)");
    }
    check_overlap_3d(t, s.setup.walls_3d, p, dx, key);
    p.vx.assign(p.size(), v[0]);
    p.vy.assign(p.size(), v[1]);
    p.vz.assign(p.size(), v[2]);
    if (stress == "geostatic") {
      double top = -std::numeric_limits<double>::infinity();
      for (double y : p.y)
        top = std::max(top, y + 0.5 * dx);
      set_geostatic(c, m, top, g_normal, p);
    }
    all.append(p);
  };
  if (s.type == "column_collapse") {
    const double r = c.real("column.width"), ht = c.real("column.height");
    const double floor = c.real("column.floor_length");
    if (r >= floor)
      c.fail("column.width", "the column does not fit on the floor");
    if (r < 4 * dx || ht < 4 * dx)
      c.fail("particles.spacing", "needs at least 4 particles across the column's radius");
    Wall3 base;
    base.name = "floor";
    base.friction = mu;
    s.setup.walls_3d.push_back(base);
    const bool quarter = c.string("column.symmetry") == "quarter";
    if (quarter)
      for (const auto& [name, normal] :
           {std::pair{"symmetry x = 0", Eigen::Vector3d::UnitX()},
            std::pair{"symmetry z = 0", Eigen::Vector3d::UnitZ()}}) {
        // A frictionless wall mirrors the material: velocity normal to it and shear
        // across it change sign, the symmetry condition.
        Wall3 mirror;
        mirror.name = name;
        mirror.friction = 0.0;
        mirror.normal = normal;
        s.setup.walls_3d.push_back(mirror);
      }
    const double far = 1.2 * floor;
    const double near = quarter ? -0.05 : -far;
    s.setup.domain = {near, far, -0.2 * ht - 0.05, 3.0 * ht + 0.2, near, far};
    Particles column = fill_cylinder(c, "column.width", m, dx, {0.0, 0.0, r, 0.0, ht});
    if (quarter) {
      std::vector<std::uint8_t> keep(column.size());
      for (std::size_t i = 0; i < column.size(); ++i)
        keep[i] = column.x[i] > 0.0 && column.z[i] > 0.0;
      column.compact(keep);
    }
    add_block(std::move(column), c, "column.width", v0, c.string("initial.stress"), false);
  } else if (s.type == "custom") {
    if (!c.has("rig.domain") || !c.has("rig.domain_z"))
      c.fail("scenario.type", "a custom 3d rig needs rig.domain and rig.domain_z");
    const std::vector<double>& d = c.reals("rig.domain");
    const std::vector<double>& dz = c.reals("rig.domain_z");
    if (!(d[0] < d[1] && d[2] < d[3] && dz[0] < dz[1]))
      c.fail("rig.domain", "needs x_min < x_max, y_min < y_max and (rig.domain_z) z_min < z_max");
    s.setup.domain = {d[0], d[1], d[2], d[3], dz[0], dz[1]};
    const config::Tables& walls = c.tables("rig.walls");
    const std::filesystem::path folder = c.source_file().parent_path();
    for (std::size_t k = 0; k < walls.size(); ++k) {
      if (walls[k]->has("removed_at") && c.boolean("gas.enabled"))
        walls[k]->fail("removed_at", "a gate is not supported with gas.enabled");
      s.setup.walls_3d.push_back(wall_3d(*walls[k], k, mu, folder));
    }
    for (const auto& t : c.tables("rig.outlets")) {
      if (!t->has("cuboid"))
        t->fail(t->has("box") ? "box" : "cuboid", "an outlet of a 3d rig is a cuboid");
      const std::vector<double>& b = t->reals("cuboid");
      s.setup.outlets_3d.push_back({{b[0], b[1], b[2]}, {b[3], b[4], b[5]}});
      if (!(s.setup.outlets_3d.back().min.array() < s.setup.outlets_3d.back().max.array()).all())
        t->fail("cuboid", "needs every minimum below its maximum");
    }
    const config::Tables& blocks = c.tables("rig.blocks");
    if (blocks.empty())
      c.fail("scenario.type", "a custom rig needs at least one [[rig.blocks]] of material");
    for (const auto& tp : blocks) {
      const Config& t = *tp;
      for (const char* key : {"box", "polygon"})
        if (t.has(key))
          t.fail(key, "a 2-D block; a 3d rig's blocks are cuboids or cylinders");
      if (t.has("cuboid") == t.has("cylinder"))
        t.fail(t.has("cuboid") ? "cuboid" : "cylinder", "give either cuboid or cylinder");
      const std::string key = t.has("cuboid") ? "cuboid" : "cylinder";
      Particles p;
      if (t.has("cuboid")) {
        const std::vector<double>& b = t.reals("cuboid");
        const Eigen::Vector3d lo(b[0], b[1], b[2]), hi(b[3], b[4], b[5]);
        if (!(lo.array() < hi.array()).all())
          t.fail("cuboid", "needs every minimum below its maximum");
        p = fill_3d(t, key, m, dx, lo, hi, [](double, double, double) { return true; });
      } else {
        p = fill_cylinder(t, key, m, dx, t.reals("cylinder"));
      }
      if (t.has("velocity") && t.reals("velocity").size() != 3)
        t.fail("velocity", "needs [vx, vy, vz] in 3d");
      add_block(std::move(p), t, key, t.has("velocity") ? t.reals("velocity") : v0,
                t.has("stress") ? t.string("stress") : c.string("initial.stress"),
                t.boolean("clip_to_walls"));
    }
    if (c.has("rig.gauge") != c.has("rig.gauge_z"))
      c.fail(c.has("rig.gauge") ? "rig.gauge" : "rig.gauge_z",
             "a 3d gauge needs both rig.gauge and rig.gauge_z");
    if (c.has("rig.gauge")) {
      s.gauge = gauge_box(c);
      const std::vector<double>& gz = c.reals("rig.gauge_z");
      if (!(gz[0] < gz[1]))
        c.fail("rig.gauge_z", "needs z_min < z_max");
      Gauge& g = s.gauge;
      g.z_min = gz[0];
      g.z_max = gz[1];
      g.capacity_mass = m.density * (g.x_max - g.x_min) * (g.y_max - g.y_min) * (g.z_max - g.z_min);
    }
  } else {
    c.fail("scenario.type", s.type + " is 2-D only for now; describe a 3d rig as custom");
  }
  for (std::size_t i = 0; i < all.size(); ++i)
    all.id[i] = static_cast<std::int64_t>(i);
  s.particles = std::move(all);
}

}  // namespace

Scenario build_scenario(const Config& c) {
  Scenario s;
  s.type = c.string("scenario.type");
  SolverParams& sp = s.setup.params;
  sp.spacing = c.real("particles.spacing");
  sp.h_factor = c.real("particles.h_factor");
  sp.kernel = c.string("particles.kernel") == "wendland_c2" ? KernelType::wendland_c2
                                                            : KernelType::cubic_spline;
  sp.cfl = c.real("solver.cfl");
  sp.fixed_dt = c.real("solver.dt");
  sp.viscosity_alpha = c.real("solver.viscosity_alpha");
  sp.viscosity_beta = c.real("solver.viscosity_beta");
  sp.artificial_stress = c.real("solver.artificial_stress");
  const double incline = c.real("solver.incline");
  if (std::abs(incline) > 90.0)
    c.fail("solver.incline", "an inclined floor steeper than 90 degrees (give -90 to 90)");
  const double gravity = c.real("solver.gravity");
  const double tilt = incline * std::numbers::pi / 180.0;
  sp.gravity_x = gravity * std::sin(tilt);
  sp.gravity_y = -gravity * std::cos(tilt);
  sp.min_neighbours = static_cast<int>(c.integer("solver.min_neighbours"));
  sp.damping = c.real("solver.damping");
  sp.resort_every = static_cast<int>(c.integer("solver.resort_every"));
  sp.neighbour_skin = c.real("solver.neighbour_skin");
  sp.min_density_ratio = c.real("solver.min_density");
  if (sp.min_density_ratio >= 1.0)
    c.fail("solver.min_density", "must be below 1 (a floor under the material's density)");
  s.end_time = c.real("time.end");
  s.stiffness_scale = c.real("material.stiffness_scale");

  const bool axisymmetric = c.string("scenario.geometry") == "axisymmetric";
  if (axisymmetric) {
    sp.geometry = Geometry::axisymmetric;
    if (s.type == "die_filling")
      c.fail("scenario.geometry",
             "die_filling is plane strain only (a fill shoe over a die is not axisymmetric)");
    if (c.boolean("gas.enabled"))
      c.fail("gas.enabled",
             "the gas phase runs in plane strain and 3-D, not in axisymmetry (scenario.geometry)");
    if (c.real("walls.depth") > 0.0)
      c.fail("walls.depth", "front and back faces exist in plane strain only (scenario.geometry)");
    if (incline != 0.0)
      c.fail("solver.incline", "tilts gravity off the axis of an axisymmetric model");
  }

  const Material m = material_from_config(c);
  s.setup.materials = {m};
  const double dx = sp.spacing, mu = c.real("walls.friction");
  const double h = sp.h_factor * dx;
  // The CFL limit: beyond C = 0.4 the explicit scheme is not stable for these models.
  const double dt_limit = 0.4 * h / sound_speed(m);
  if (sp.fixed_dt > dt_limit)
    c.fail("solver.dt", "above the CFL limit 0.4 h / c = " + number(dt_limit) +
                            " s (c = sqrt((K + 4G/3)/rho) = " + number(sound_speed(m)) + " m/s)");
  if (sp.cfl > 0.4)
    c.fail("solver.cfl", "above the stable limit 0.4");
  // The step can only shrink below C h / c as the material moves, so this count is a lower
  // bound: a run beyond it is a slip (1e-300 for 1e-3, a modulus in Pa for one in MPa), not
  // one to start and kill days later.
  const double largest_dt = sp.fixed_dt > 0.0 ? sp.fixed_dt : sp.cfl * h / sound_speed(m);
  const double steps = s.end_time / largest_dt;
  if (!(steps <= kMaxSteps)) {
    const char* key = sp.fixed_dt > 0.0 ? "solver.dt" : "material.bulk_modulus";
    c.fail(key, "would need at least " + number(steps) + " time steps to time.end = " +
                    number(s.end_time) + " s (dt = " + number(largest_dt) + " s), more than " +
                    number(kMaxSteps) + "; change " + key + " or time.end");
  }

  if (c.string("scenario.geometry") == "3d") {
    sp.geometry = Geometry::three_d;
    if (c.real("walls.depth") > 0.0)
      c.fail("walls.depth", "front and back faces are a plane-strain model; a 3d rig has walls");
    build_3d(c, s, m, -sp.gravity_y);
    if (c.boolean("gas.enabled"))
      s.setup.gas = gas_params(c, s.setup.domain, dx, true);
    return s;
  }

  if (c.string("column.symmetry") != "full")
    c.fail("column.symmetry", "a 3d key in a 2-D scenario (scenario.geometry)");
  for (const char* key : {"gas.z_min", "gas.z_max"})
    if (c.has(key))
      c.fail(key, "a 3d key in a 2-D scenario (scenario.geometry)");

  std::string fill_key;
  double surface = 0.0;  // free-surface height of the initial fill
  Domain gas_box;        // the gas grid; the domain unless the geometry picks one
  // The axis of an axisymmetric model: a frictionless wall at r = 0 down to `bottom`,
  // whose dummies mirror the material (v_r and σ_rz change sign: the symmetry condition).
  auto axis = [](double top, double bottom) {
    return wall("axis", {{0.0, top}, {0.0, bottom}}, 0.0);
  };
  // A floor through the axis starts this far on its other side (a whole number of
  // spacings, so that its dummies lie on the particles' lattice): its dummies there
  // are the floor's mirror image.
  const double beyond_axis = -8.0 * dx;
  if (s.type == "custom") {
    build_rig(c, s, m, -sp.gravity_y);
  } else if (s.type == "column_collapse") {
    const double w = c.real("column.width"), ht = c.real("column.height");
    const double floor = c.real("column.floor_length");
    if (w >= floor)
      c.fail("column.width", "the column does not fit on the floor");
    if (w < 4 * dx || ht < 4 * dx)
      c.fail("particles.spacing", "needs at least 4 particles across the column");
    if (axisymmetric)
      s.setup.walls = {axis(2.0 * ht + 0.1, 0.0), wall("floor", {{beyond_axis, 0.0}, {floor, 0.0}}, mu)};
    else
      s.setup.walls = {
          wall("back wall and floor", {{0.0, 2.0 * ht + 0.1}, {0.0, 0.0}, {floor, 0.0}}, mu)};
    check_particle_count(c, "column.width", w, ht, dx);
    fill_block(s.particles, 0.0, 0.0, w, ht, dx, m, sp.geometry);
    s.setup.domain = {-0.1 * floor, 1.2 * floor, -0.2 * ht - 0.05, 3.0 * ht + 0.2};
    fill_key = "column.width";
    surface = ht;
  } else if (s.type == "die_filling") {
    const double sw = c.real("die.shoe_width"), sh = c.real("die.shoe_height");
    const double fill = c.real("die.fill_height"), dw = c.real("die.die_width");
    const double dd = c.real("die.die_depth"), gap = c.real("die.gap");
    if (fill > sh)
      c.fail("die.fill_height", "the material overlaps the shoe's lid (die.shoe_height)");
    // The shoe starts with its front (right) wall `gap` before the die's left edge, so
    // x = 0 is the shoe's back wall; the die spans [sw + gap, sw + gap + dw].
    const double die_left = sw + gap, die_right = die_left + dw;
    // The shoe passes the die completely and stops `gap` beyond it: stopping with its back
    // wall's lower end right at the die's far edge would pinch the material there.
    const double travel = 2.0 * gap + dw + sw;
    const double plate_end = die_right + sw + 0.02;
    // The plate reaches a shoe width behind the shoe's start: a grain thrown backwards
    // out of the shoe (one left the 20 mm the plate had there at 0.7 m/s) stays on it.
    s.setup.walls.push_back(wall("base plate and die",
                                 {{-sw, 0.0},
                                  {die_left, 0.0},
                                  {die_left, -dd},
                                  {die_right, -dd},
                                  {die_right, 0.0},
                                  {plate_end + travel, 0.0}},
                                 mu));
    Wall shoe = wall("fill shoe", {{sw, 0.0}, {sw, sh}, {0.0, sh}, {0.0, 0.0}}, mu);
    // The shoe slides on the plate: the die's material below its walls' ends is not
    // touched by them.
    shoe.acts_beyond_ends = false;
    MotionPass forward;
    forward.distance = travel;
    forward.speed = c.real("die.shoe_speed");
    forward.acceleration = c.real("die.shoe_acceleration");
    shoe.motion.passes.push_back(forward);
    if (c.integer("die.passes") >= 2) {
      MotionPass back = forward;
      back.start_time = pass_duration(forward) + c.real("die.dwell");
      back.distance = -travel;
      shoe.motion.passes.push_back(back);
    }
    s.setup.walls.push_back(shoe);
    // The shoe's front and back faces travel with it; the die's and the plate's are fixed.
    s.setup.side_faces.moving_wall = static_cast<int>(s.setup.walls.size()) - 1;
    check_particle_count(c, "die.fill_height", sw, fill, dx);
    fill_block(s.particles, 0.0, 0.0, sw, fill, dx, m, sp.geometry);
    s.setup.domain = {-sw - 0.05, plate_end + travel + 0.05, -dd - 0.02, sh + 0.05};
    // Powder past either end of the plate has left the rig (a grain thrown out of the
    // shoe): it is removed and counted as spilled (the discharged mass), so that one
    // grain does not end the run by leaving the domain.
    const double far = std::numeric_limits<double>::infinity();
    s.setup.outlets = {{-far, -sw, far}, {plate_end + travel, far, far}};
    s.gauge.active = true;
    s.gauge.x_min = die_left;
    s.gauge.x_max = die_right;
    s.gauge.y_min = -dd;
    s.gauge.y_max = 0.0;
    s.gauge.capacity_mass = m.density * dw * dd;
    // The gas grid: the die and a shoe width either side of it, from below the die's
    // floor to the middle of the shoe's head space, whose air is at atmospheric pressure
    // (its volume only trades places with the die's). The plate lies on cell faces.
    const double cell = gas_cell(c, dx);
    const double side = std::ceil(sw / cell) * cell;
    const double top = std::max(std::floor(0.5 * (fill + sh) / cell), 1.0) * cell;
    gas_box = {die_left - side, die_right + side, -(std::ceil(dd / cell) + 1.0) * cell, top};
    fill_key = "die.fill_height";
    surface = fill;
  } else {
    const double w = c.real("silo.width"), fill = c.real("silo.fill_height");
    const double wall_h = c.real("silo.wall_height"), slot = c.real("silo.outlet_width");
    if (fill > wall_h)
      c.fail("silo.fill_height", "above silo.wall_height");
    if (slot >= w)
      c.fail("silo.outlet_width", "not narrower than silo.width");
    if (slot < 3 * dx)
      c.fail("silo.outlet_width", "needs at least 3 particles across the slot");
    // In axisymmetry the silo is a cylinder of diameter silo.width with a central
    // circular orifice of diameter silo.outlet_width: its half-plane r ≥ 0 holds the
    // material, the axis passes through the orifice to the outlet.
    const double left = axisymmetric ? 0.0 : 0.5 * (w - slot);
    const double right = axisymmetric ? 0.5 * slot : left + slot;
    const double outer = axisymmetric ? 0.5 * w : w;
    // A hopper's walls rise from the slot's edges at hopper_angle from the vertical and
    // meet the silo walls at hopper_top; a flat bottom is a hopper of 90°.
    double hopper_top = 0.0;
    const bool hopper = c.has("silo.hopper_angle");
    if (hopper) {
      const double angle = c.real("silo.hopper_angle");
      if (!(angle > 0.0 && angle < 90.0))
        c.fail("silo.hopper_angle", "give an angle from the vertical between 0 and 90 degrees");
      hopper_top = (outer - right) / std::tan(angle * std::numbers::pi / 180.0);
      if (hopper_top >= wall_h)
        c.fail("silo.hopper_angle", "the hopper's walls would reach " + number(hopper_top) +
                                        " m, above silo.wall_height");
    }
    const std::string bottom = hopper ? "hopper" : "floor";
    if (axisymmetric)
      s.setup.walls = {axis(wall_h, -3.0 * h),
                       wall("wall and " + bottom,
                            {{right, 0.0}, {outer, hopper_top}, {outer, wall_h}}, mu)};
    else
      s.setup.walls = {
          wall("left wall and " + bottom, {{0.0, wall_h}, {0.0, hopper_top}, {left, 0.0}}, mu),
          wall("right wall and " + bottom, {{right, 0.0}, {w, hopper_top}, {w, wall_h}}, mu)};
    if (c.has("silo.gate_open")) {
      const double open = c.real("silo.gate_open");
      if (open >= c.real("time.end"))
        c.fail("silo.gate_open", "the gate would open at " + number(open) +
                                     " s, not before the end of the run (time.end = " +
                                     number(c.real("time.end")) + " s)");
      if (c.boolean("gas.enabled"))
        c.fail("silo.gate_open", "a gate is not supported with gas.enabled");
      Wall gate = wall("gate", {{left, 0.0}, {right, 0.0}}, mu);
      gate.removed_at = open;
      s.setup.walls.push_back(gate);
    }
    // Particles are removed a few smoothing lengths below the slot.
    s.setup.outlets = {{-0.5 * w, 1.5 * w, -3.0 * h}};
    check_particle_count(c, "silo.fill_height", w, fill, dx);
    fill_block(s.particles, 0.0, 0.0, outer, fill, dx, m, sp.geometry);
    if (hopper)
      drop_behind_walls(s.particles, s.setup.walls, dx);
    s.setup.domain = {-0.5 * w, 1.5 * w, -6.0 * h - 0.1, wall_h + 0.1};
    fill_key = "silo.fill_height";
    surface = fill;
  }
  if (s.particles.size() == 0)
    c.fail("particles.spacing", "no particle fits the geometry");
  s.setup.side_faces.depth = c.real("walls.depth");
  s.setup.side_faces.friction = c.real("walls.side_friction");
  if (s.setup.side_faces.friction > 0.0 && s.setup.side_faces.depth == 0.0)
    c.fail("walls.side_friction", "needs walls.depth, the distance between the faces");
  if (c.boolean("gas.enabled")) {
    if (s.type != "die_filling")
      gas_box = s.setup.domain;
    s.setup.gas = gas_params(c, gas_box, dx, false);
  }
  check_wall_extent(c, s);
  if (axisymmetric && !s.setup.outlets.empty())
    s.warnings.push_back(
        "an axisymmetric discharge is not resolved where the flow converges on the axis: a "
        "ring that moves inwards keeps its volume, so its cross-section in the r-z plane "
        "grows (30 times near the axis of a silo after 2.5 s), the particles there lose their "
        "neighbours within the fixed smoothing length and fall freely; the discharge rate "
        "is not valid (docs/sph.md, Axisymmetry)");
  if (s.type == "custom")
    return s;  // each block checked, moved and stressed on its own (build_rig)
  check_overlap(c, s.setup.walls, s.particles, dx, fill_key);

  Particles& p = s.particles;
  p.vx.assign(p.size(), c.real("initial.velocity_x"));
  p.vy.assign(p.size(), c.real("initial.velocity_y"));
  if (c.string("initial.stress") == "geostatic")
    set_geostatic(c, m, surface, -sp.gravity_y, p);
  return s;
}

}  // namespace grainflow::sph
