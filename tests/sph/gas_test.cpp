// The gas phase (gas.h): Darcy flow of the air the moving solid displaces.
//   1. A bed moving down a closed channel pushes the air below it up through itself:
//      the pressure under it is v L / (k/μ) and its gradient inside v / (k/μ).
//   2. Material at rest, and a wall sweeping through open air, make no pressure.
//   3. A plug released above the closed bottom of a frictionless channel falls at the
//      Darcy terminal speed v_t = (k/μ) ρ g, at which the escaping air carries its weight
//      (free fall without the gas phase).
// And in 3-D (a cubic grid, walls that are solids):
//   4. A bed uniform through the depth of a closed channel gives the plane-strain grid's
//      pressures in every layer.
//   5. A plate thinner than a cell, between two rows of cell centres, closes the faces
//      across it as a wall through them does.
//   6. A plug released above the closed bottom of a frictionless square tube falls at the
//      same terminal speed; a solid block sweeping through open air makes no pressure.
#include <catch2/catch.hpp>
#include <cmath>

#include "grainflow/sph/gas.h"
#include "grainflow/sph/solver3d.h"
#include "scenes.h"

using namespace grainflow::sph;

namespace {

constexpr double kGrainDensity = 2650.0, kGrainDiameter = 397e-6, kAir = 1.8e-5;
constexpr double kWidth = 0.02;  // channel width [m]

Material sand_grains() {
  Material m = test::sand(30.0, 0.01);
  m.grain_density = kGrainDensity;
  m.grain_diameter = kGrainDiameter;
  return m;
}

// A channel closed at y = 0 between x = 0 and kWidth, open at the top.
Wall channel(double friction) {
  return test::polyline({{0.0, 0.2}, {0.0, 0.0}, {kWidth, 0.0}, {kWidth, 0.2}}, friction);
}

GasParams grid(double top) {
  GasParams g;
  g.enabled = true;
  g.viscosity = kAir;
  g.cell = 0.002;
  g.x_min = -0.01;
  g.x_max = kWidth + 0.01;
  g.y_min = -0.004;
  g.y_max = top;
  return g;
}

double bed_conductance() {
  return kozeny_carman_permeability(kGrainDiameter, 1540.0 / kGrainDensity) / kAir;
}

const std::vector<Eigen::Vector2d> kAtRest{Eigen::Vector2d::Zero()};

}  // namespace

TEST_CASE("Kozeny-Carman permeability of paper A's sand", "[gas]") {
  // d = 397 µm, ε = 1 − 1540/2650 = 0.419: k = d² ε³ / (180 (1 − ε)²) ≈ 1.9e-10 m².
  const double eps = 1.0 - 1540.0 / 2650.0;
  const double k = kozeny_carman_permeability(kGrainDiameter, 1.0 - eps);
  CHECK(k == Approx(kGrainDiameter * kGrainDiameter * eps * eps * eps /
                    (180.0 * (1.0 - eps) * (1.0 - eps))));
  CHECK(k == Approx(1.9e-10).epsilon(0.02));
}

TEST_CASE("a bed moving down a closed channel drives the displaced air through itself", "[gas]") {
  const Material m = sand_grains();
  constexpr double v = 0.1, bottom = 0.01, length = 0.04, dx = 0.001;
  Particles p = test::lattice_block(0.0, bottom, kWidth, length, dx, m);
  for (std::size_t i = 0; i < p.size(); ++i)
    p.vy[i] = -v;
  GasPhase gas(grid(0.07), {m});
  gas.solve(p, {channel(0.0)}, kAtRest, kAtRest);
  const double kappa = bed_conductance();
  const double expected = v * length / kappa;  // ≈ 378 Pa
  // Under the bed the air is at one pressure: the bed's drop.
  const Eigen::Vector2d below = gas.pressure_gradient({0.5 * kWidth, 0.5 * bottom});
  CHECK(std::abs(below.y()) < 0.01 * v / kappa);
  const auto& pr = gas.pressure();
  const long i = 5 + 5;  // the column of cells at x = 0.011 m, inside the channel
  const auto at = [&](double y) {
    const long j = static_cast<long>(std::floor((y + 0.004) / 0.002));
    return pr[static_cast<std::size_t>(j * gas.cells_x() + i)];
  };
  INFO("pressure under the bed " << at(0.005) << " Pa, Darcy " << expected << " Pa");
  CHECK(at(0.005) == Approx(expected).epsilon(0.08));
  // Inside the bed the gradient is v/κ, pushing the bed up.
  const Eigen::Vector2d inside = gas.pressure_gradient({0.011, bottom + 0.5 * length});
  CHECK(-inside.y() == Approx(v / kappa).epsilon(0.05));
  CHECK(std::abs(inside.x()) < 0.01 * v / kappa);
  // Above the bed the air is open to the atmosphere.
  CHECK(std::abs(at(0.061)) < 0.02 * expected);
  CHECK(gas.max_pressure() == Approx(at(0.005)).epsilon(0.02));
}

TEST_CASE("material at rest and a wall in open air make no pressure", "[gas]") {
  const Material m = sand_grains();
  Particles p = test::lattice_block(0.0, 0.0, kWidth, 0.03, 0.001, m);
  GasPhase gas(grid(0.07), {m});
  gas.solve(p, {channel(0.6)}, kAtRest, kAtRest);
  for (double value : gas.pressure())
    CHECK(value == 0.0);
  // An empty channel moving sideways at 0.4 m/s: the air it sweeps flows around freely.
  const std::vector<Eigen::Vector2d> moving{{0.4, 0.0}};
  gas.solve(Particles{}, {channel(0.6)}, kAtRest, moving);
  double largest = 0.0;
  for (double value : gas.pressure())
    largest = std::max(largest, std::abs(value));
  CHECK(largest < 1.0);  // Pa, against hundreds of pascals through a bed
}

TEST_CASE("a plug falls onto a closed bottom at the Darcy terminal speed", "[gas]") {
  const Material m = sand_grains();
  const auto fall_speed = [&](bool with_gas) {
    SolverSetup setup;
    setup.params.spacing = 0.001;
    setup.materials = {m};
    setup.walls = {channel(0.0)};
    setup.domain = {-0.05, 0.07, -0.05, 0.25};
    if (with_gas)
      setup.gas = grid(0.08);
    Particles p = test::lattice_block(0.0, 0.04, kWidth, 0.02, 0.001, m);
    Solver solver(setup, std::move(p));
    // 5 time constants κρ (16 ms) of approach to the terminal speed; the plug has fallen
    // about 12 mm of its 40 mm gap by then (31 mm in free fall).
    while (solver.time() < 0.08)
      solver.step();
    double vy = 0.0;
    for (double v : solver.particles().vy)
      vy += v;
    REQUIRE(test::all_finite(solver.particles()));
    return -vy / static_cast<double>(solver.particles().size());
  };
  const double terminal = bed_conductance() * 1540.0 * 9.81;  // ≈ 0.16 m/s
  const double with_gas = fall_speed(true);
  INFO("plug speed " << with_gas << " m/s, Darcy terminal speed " << terminal << " m/s");
  CHECK(with_gas == Approx(terminal).epsilon(0.1));
  CHECK(fall_speed(false) == Approx(9.81 * 0.08).epsilon(0.05));  // free fall
}

namespace {

// A cuboid of particles on the lattice dx from (x0, y0, z0), at rest.
Particles cuboid(const Eigen::Vector3d& lo, const Eigen::Vector3d& size, double dx,
                 const Material& m) {
  Particles p;
  p.dim = 3;
  const auto n = [&](int a) { return std::lround(size[a] / dx); };
  std::int64_t id = 0;
  for (long k = 0; k < n(2); ++k)
    for (long j = 0; j < n(1); ++j)
      for (long i = 0; i < n(0); ++i)
        p.add(lo.x() + (static_cast<double>(i) + 0.5) * dx,
              lo.y() + (static_cast<double>(j) + 0.5) * dx,
              lo.z() + (static_cast<double>(k) + 0.5) * dx, m.density * dx * dx * dx, m.density, 0,
              id++);
  return p;
}

// A tube closed at y = 0 with the material inside x, z in [0, width] × [0, depth]: the
// solid around a box whose top is far above.
Wall3 tube(double width, double depth, double friction) {
  Wall3 w;
  w.name = "tube";
  w.shape = Wall3::Shape::box;
  w.min = {0.0, 0.0, 0.0};
  w.max = {width, 1.0, depth};
  w.friction = friction;
  return w;
}

// The 2-D grid of grid() with a depth: the tube's z sides on cell faces, a cell beyond.
GasParams grid_3d(double top, double depth, double cell) {
  GasParams g = grid(top);
  g.cell = cell;
  g.x_min = -2.0 * cell;
  g.x_max = kWidth + 2.0 * cell;
  g.y_min = -cell;
  g.z_min = -cell;
  g.z_max = depth + cell;
  return g;
}

const std::vector<Eigen::Vector3d> kAtRest3{Eigen::Vector3d::Zero()};

}  // namespace

TEST_CASE("3-D: a bed uniform through the depth gives the plane-strain pressures", "[gas][3d]") {
  const Material m = sand_grains();
  constexpr double v = 0.1, bottom = 0.01, length = 0.04, dx = 0.001, cell = 0.002;
  constexpr double depth = 0.008;
  // Plane strain: the channel of the tests above on the same cells.
  GasParams g2 = grid_3d(0.07, depth, cell);
  Particles p2 = test::lattice_block(0.0, bottom, kWidth, length, dx, m);
  for (std::size_t i = 0; i < p2.size(); ++i)
    p2.vy[i] = -v;
  GasPhase plane(g2, {m});
  plane.solve(p2, {channel(0.0)}, kAtRest, kAtRest);
  // 3-D: the same bed through the depth of a closed tube.
  Particles p3 = cuboid({0.0, bottom, 0.0}, {kWidth, length, depth}, dx, m);
  for (std::size_t i = 0; i < p3.size(); ++i)
    p3.vy[i] = -v;
  GasPhase3 solid(g2, {m});
  solid.solve(p3, {tube(kWidth, depth, 0.0)}, kAtRest3, kAtRest3);
  REQUIRE(solid.cells_x() == plane.cells_x());
  REQUIRE(solid.cells_y() == plane.cells_y());
  REQUIRE(solid.cells(2) == 6);  // the depth's four cells and one beyond either side
  const double largest = plane.max_pressure();
  REQUIRE(largest == Approx(v * length / bed_conductance()).epsilon(0.08));  // ≈ 378 Pa
  // Every layer inside the tube holds the plane-strain field; cells in the solid are at
  // atmospheric pressure (the plane-strain grid's cells outside the channel are open air).
  const long nx = plane.cells_x(), ny = plane.cells_y();
  double worst = 0.0, in_solid = 0.0;
  for (long k = 0; k < solid.cells(2); ++k)
    for (long j = 0; j < ny; ++j)
      for (long i = 0; i < nx; ++i) {
        const double here = solid.pressure()[static_cast<std::size_t>((k * ny + j) * nx + i)];
        const double pp = plane.pressure()[static_cast<std::size_t>(j * nx + i)];
        const bool inside = k >= 1 && k <= 4 && i >= 2 && i < nx - 2 && j >= 1;
        if (inside)
          worst = std::max(worst, std::abs(here - pp));
        else
          in_solid = std::max(in_solid, std::abs(here));
      }
  INFO("largest plane-strain pressure " << largest << " Pa; 3-D differs by " << worst << " Pa");
  CHECK(worst < 1e-9 * largest);
  CHECK(in_solid < 1e-9 * largest);
  // The drag field too: the gradient inside the bed.
  const Eigen::Vector3d inside = solid.pressure_gradient({0.011, bottom + 0.5 * length, 0.003});
  const Eigen::Vector2d inside2 = plane.pressure_gradient({0.011, bottom + 0.5 * length});
  CHECK(inside.y() == Approx(inside2.y()).epsilon(1e-9));
  CHECK(std::abs(inside.z()) < 1e-9 * std::abs(inside2.y()));
}

TEST_CASE("3-D: a plate thinner than a cell between two cell centres closes the faces",
          "[gas][3d]") {
  const Material m = sand_grains();
  constexpr double v = 0.1, bottom = 0.01, length = 0.04, dx = 0.001, cell = 0.002;
  constexpr double depth = 0.008;
  const GasParams g = grid_3d(0.07, depth, cell);
  Particles p = cuboid({0.0, bottom, 0.0}, {kWidth, length, depth}, dx, m);
  for (std::size_t i = 0; i < p.size(); ++i)
    p.vy[i] = -v;
  // The tube with its floor at y = 0, on the cell faces between the rows of centres at
  // y = ±1 mm ...
  GasPhase3 floored(g, {m});
  floored.solve(p, {tube(kWidth, depth, 0.0)}, kAtRest3, kAtRest3);
  // ... and open below, closed instead by a plate 0.8 mm thick between those centres,
  // 0.6 mm from either: neither centre is inside it.
  Wall3 open_tube = tube(kWidth, depth, 0.0);
  open_tube.min.y() = -1.0;
  Wall3 plate;
  plate.name = "plate";
  plate.shape = Wall3::Shape::box;
  plate.material_inside = false;
  plate.min = {-0.001, -0.0004, -0.001};
  plate.max = {kWidth + 0.001, 0.0004, depth + 0.001};
  const std::vector<Eigen::Vector3d> rest2{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  GasPhase3 plated(g, {m});
  plated.solve(p, {open_tube, plate}, rest2, rest2);
  // Without the plate the air escapes through the grid's lower edge.
  GasPhase3 open(g, {m});
  open.solve(p, {open_tube}, kAtRest3, kAtRest3);
  const double largest = floored.max_pressure();
  REQUIRE(largest == Approx(v * length / bed_conductance()).epsilon(0.08));
  double worst = 0.0;
  const long nx = floored.cells_x(), ny = floored.cells_y();
  for (long k = 1; k <= 4; ++k)
    for (long j = 1; j < ny; ++j)
      for (long i = 2; i < nx - 2; ++i) {
        const auto c = static_cast<std::size_t>((k * ny + j) * nx + i);
        worst = std::max(worst, std::abs(plated.pressure()[c] - floored.pressure()[c]));
      }
  INFO("floored tube " << largest << " Pa; with the plate " << plated.max_pressure()
                       << " Pa (largest difference " << worst << " Pa); open "
                       << open.max_pressure() << " Pa");
  CHECK(worst < 1e-9 * largest);
  CHECK(open.max_pressure() < 0.5 * largest);
}

TEST_CASE("3-D: a solid block sweeping through open air makes no pressure", "[gas][3d]") {
  const Material m = sand_grains();
  GasParams g = grid_3d(0.07, 0.02, 0.002);
  Wall3 block;
  block.name = "block";
  block.shape = Wall3::Shape::box;
  block.material_inside = false;
  block.min = {0.004, 0.02, 0.004};
  block.max = {0.016, 0.04, 0.016};
  block.motion.passes.push_back({});  // moves: its faces are found at every solve
  GasPhase3 gas(g, {m});
  const std::vector<Eigen::Vector3d> moving{{0.4, 0.0, 0.0}};
  gas.solve(Particles{}, {block}, {Eigen::Vector3d(0.0013, 0.0, 0.0)}, moving);
  double largest = 0.0;
  for (double value : gas.pressure())
    largest = std::max(largest, std::abs(value));
  CHECK(largest < 1.0);  // Pa, against hundreds of pascals through a bed
  // Inside the block every face carries its speed: no pressure at all.
  CHECK(gas.pressure()[static_cast<std::size_t>((5 * gas.cells_y() + 15) * gas.cells_x() + 7)] ==
        Approx(0.0).margin(1e-12));
}

TEST_CASE("3-D: a plug falls onto a closed bottom at the Darcy terminal speed", "[gas][3d]") {
  const Material m = sand_grains();
  constexpr double dx = 0.002, depth = kWidth;
  const auto fall_speed = [&](bool with_gas) {
    SolverSetup setup;
    setup.params.geometry = Geometry::three_d;
    setup.params.spacing = dx;
    setup.materials = {m};
    setup.walls_3d = {tube(kWidth, depth, 0.0)};
    setup.domain = {-0.05, 0.07, -0.05, 0.25, -0.05, 0.07};
    if (with_gas)
      setup.gas = grid_3d(0.08, depth, 0.004);
    Solver3 solver(setup, cuboid({0.0, 0.04, 0.0}, {kWidth, 0.02, depth}, dx, m));
    // As in plane strain: 5 time constants κρ of approach to the terminal speed.
    while (solver.time() < 0.08)
      solver.step();
    double vy = 0.0;
    for (double v : solver.particles().vy)
      vy += v;
    REQUIRE(test::all_finite(solver.particles()));
    return -vy / static_cast<double>(solver.particles().size());
  };
  const double terminal = bed_conductance() * 1540.0 * 9.81;  // ≈ 0.16 m/s
  const double with_gas = fall_speed(true);
  INFO("plug speed " << with_gas << " m/s, Darcy terminal speed " << terminal << " m/s");
  CHECK(with_gas == Approx(terminal).epsilon(0.1));
  CHECK(fall_speed(false) == Approx(9.81 * 0.08).epsilon(0.05));  // free fall
}
