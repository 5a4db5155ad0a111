// The 3-D solver (solver3d.h) on small scenes: a geostatic column at rest in a
// frictionless box keeps the weight above as its vertical stress (dx = 4 mm, 12 × 20 × 12
// particles, stiffness × 0.01); results do not depend
// on the thread count; a restart from the state of a step reproduces the uninterrupted
// run bit for bit; walls of every shape keep the material out; mass is conserved; a block
// slides by Coulomb's law, also on a floor that moves; an elastic pulse travels at the P-wave speed.
#include <omp.h>

#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

#include <Eigen/Dense>

#include "scenes.h"
#include "grainflow/sph/solver3d.h"

using namespace grainflow::sph;

namespace {

// A cuboid of particles on the lattice dx from (0, 0, 0), at rest.
Particles cuboid(double wx, double h, double wz, double dx, const Material& m) {
  Particles p;
  p.dim = 3;
  const auto nx = std::lround(wx / dx), ny = std::lround(h / dx), nz = std::lround(wz / dx);
  std::int64_t id = 0;
  for (long k = 0; k < nz; ++k)
    for (long j = 0; j < ny; ++j)
      for (long i = 0; i < nx; ++i)
        p.add((static_cast<double>(i) + 0.5) * dx, (static_cast<double>(j) + 0.5) * dx,
              (static_cast<double>(k) + 0.5) * dx, m.density * dx * dx * dx, m.density, 0, id++);
  return p;
}

SolverSetup box_setup(double dx, const Material& m, double width, double friction) {
  SolverSetup setup;
  setup.params.geometry = Geometry::three_d;
  setup.params.spacing = dx;
  setup.materials = {m};
  Wall3 box;
  box.name = "box";
  box.shape = Wall3::Shape::box;
  box.min = {0.0, 0.0, 0.0};
  box.max = {width, 1.0, width};
  box.friction = friction;
  setup.walls_3d = {box};
  setup.domain = {-0.05, width + 0.05, -0.05, 0.3, -0.05, width + 0.05};
  return setup;
}

double mass_of(const Particles& p) {
  double s = 0.0;
  for (double m : p.mass)
    s += m;
  return s;
}

}  // namespace

TEST_CASE("3-D geostatic column at rest in a box", "[sph][3d]") {
  const double dx = 0.004, width = 0.048, height = 0.08, g = 9.81, phi = 35.0;
  const Material m = test::sand(phi, 0.01);
  const double k0 = default_k0(m);
  Particles p = cuboid(width, height, width, dx, m);
  test::set_lithostatic(p, height, k0);
  const double mass0 = mass_of(p);
  std::map<std::int64_t, double> y0;
  for (std::size_t i = 0; i < p.size(); ++i)
    y0[p.id[i]] = p.y[i];
  // Settled with velocity damping from the geostatic start (which is not the SPH
  // discretisation's own equilibrium near the walls and the surface), then undamped.
  SolverSetup setup = box_setup(dx, m, width, 0.0);
  setup.params.damping = 60.0;
  Solver3 settle(setup, std::move(p));
  while (settle.time() < 0.1)
    settle.step();
  setup.params.damping = 0.0;
  Solver3 solver(setup, settle.particles(), settle.time(), settle.step_count(), 0.0, true);
  std::map<std::int64_t, Eigen::Vector3d> start;
  for (std::size_t i = 0; i < solver.particles().size(); ++i)
    start[solver.particles().id[i]] = {solver.particles().x[i], solver.particles().y[i],
                                       solver.particles().z[i]};
  while (solver.time() < 0.16)
    solver.step();
  const Particles& q = solver.particles();
  CHECK(mass_of(q) == Approx(mass0).epsilon(1e-12));
  double drift = 0.0, worst = 0.0, worst_wall = 0.0, ratio = 0.0, sym = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < q.size(); ++i) {
    const Eigen::Vector3d x(q.x[i], q.y[i], q.z[i]);
    drift = std::max(drift, (x - start[q.id[i]]).norm());
    const double depth = height - y0[q.id[i]];
    if (depth < 4.0 * dx)
      continue;  // the free surface's kernel is truncated
    const double expected = -m.density * g * depth;
    const double err = std::abs(q.syy[i] - expected) / std::abs(expected);
    // Within 2Δx of a side wall the dummies' Shepard average stands in for the missing
    // material; its error there is measured and bounded separately.
    const double side = std::min({q.x[i], width - q.x[i], q.z[i], width - q.z[i]});
    (side < 2.0 * dx ? worst_wall : worst) = std::max(side < 2.0 * dx ? worst_wall : worst, err);
    ratio += q.sxx[i] / q.syy[i];
    sym = std::max(sym, std::abs(q.sxx[i] - q.szz[i]) / std::abs(q.syy[i]));
    ++n;
  }
  ratio /= n;
  INFO("max |σ_v error| " << worst << " inside, " << worst_wall << " by the walls, σ_x/σ_v " << ratio << " (k0 " << k0 << "), |σ_x − σ_z|/σ_v "
                          << sym << ", drift " << drift / dx << " dx, wall corrections "
                          << solver.wall_corrections());
  // Measured at 12 particles across: 3.0 % inside (the ring next to the wall band, all
  // depths), 4.4 % by the walls; 2-D's 3 % holds at 20 across.
  CHECK(worst < 0.035);
  CHECK(worst_wall < 0.05);
  CHECK(std::abs(ratio - k0) < 0.05);
  CHECK(sym < 0.02);  // x and z are alike in a square box
  CHECK(drift < 0.02 * dx);
  CHECK(solver.wall_corrections() == 0);
}

namespace {

// A column collapsing against a back plane and along a floor plane, between side planes.
Particles collapse(int threads, int steps, Particles* restart_from = nullptr,
                   int restart_at = 0) {
  omp_set_num_threads(threads);
  const double dx = 0.005;
  const Material m = test::sand(30.0, 0.01);
  SolverSetup setup;
  setup.params.geometry = Geometry::three_d;
  setup.params.spacing = dx;
  setup.params.resort_every = 7;
  setup.materials = {m};
  Wall3 floor, back, cyl;
  floor.name = "floor";
  back.name = "back";
  back.point = {0.0, 0.0, 0.0};
  back.normal = {1.0, 0.0, 0.0};
  cyl.name = "tube";
  cyl.shape = Wall3::Shape::cylinder;
  cyl.centre_x = 0.05;
  cyl.centre_z = 0.02;
  cyl.radius = 0.2;
  cyl.y_min = -0.1;
  cyl.y_max = 0.5;
  setup.walls_3d = {floor, back, cyl};
  setup.domain = {-0.05, 0.3, -0.05, 0.2, -0.2, 0.25};
  Particles p = cuboid(0.03, 0.06, 0.04, dx, m);
  test::set_lithostatic(p, 0.06, 0.4);
  Solver3 solver(setup, std::move(p));
  for (int k = 0; k < steps; ++k) {
    solver.step();
    if (restart_from && k + 1 == restart_at) {
      *restart_from = solver.particles();
      Solver3 again(setup, solver.particles(), solver.time(), solver.step_count(),
                    solver.discharged_mass(), true);
      for (int q = k + 1; q < steps; ++q)
        again.step();
      return again.particles();
    }
  }
  return solver.particles();
}

}  // namespace

TEST_CASE("3-D results do not depend on the thread count, and restart bit for bit",
          "[sph][3d][determinism]") {
  const Particles a = collapse(1, 150), b = collapse(2, 150);
  Particles at;
  const Particles c = collapse(1, 150, &at, 80);
  REQUIRE(a.size() == b.size());
  REQUIRE(a.size() == c.size());
  bool moved = false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    REQUIRE(a.id[i] == b.id[i]);
    REQUIRE(a.x[i] == b.x[i]);
    REQUIRE(a.z[i] == b.z[i]);
    REQUIRE(a.vy[i] == b.vy[i]);
    REQUIRE(a.sxz[i] == b.sxz[i]);
    REQUIRE(a.density[i] == b.density[i]);
    REQUIRE(a.id[i] == c.id[i]);
    REQUIRE(a.x[i] == c.x[i]);
    REQUIRE(a.vz[i] == c.vz[i]);
    REQUIRE(a.syz[i] == c.syz[i]);
    if (a.vx[i] > 1e-2)
      moved = true;
    CHECK(a.x[i] > 0.0);  // the back plane holds
    CHECK(a.y[i] > 0.0);  // the floor holds
  }
  CHECK(moved);
}

// A strong block (cohesion 50 kPa: a rigid body) on an inclined floor plane (gravity
// turned by θ about z) with friction μ slides with a = g (sin θ − μ cos θ); the 2-D
// version of this test is sliding_block_test. Measured: 2.287 m/s² on 30° with μ = 0.3
// against 2.356 (−3.0 %; 2-D: −2.5 %; with μ = 0: 4.902 against 4.905). The moduli are
// scaled by 0.1: unscaled, the block's stress in 3-D is noise (σ_yy of the first layer
// from −4.7 to +2.6 kPa around the weight's −0.26 kPa), the positive wall pair forces
// add up to 1.3 times the load and the block slides 20 % slower (docs/sph.md, "3-D").
TEST_CASE("a 3-D block slides down an incline by Coulomb's law", "[sph][3d]") {
  const double dx = 0.0025, g = 9.81, theta = 30.0, mu = 0.3;
  const double th = theta * std::numbers::pi / 180.0;
  Material m = test::sand(30.0, 0.1);
  m.model = DruckerPrager{30.0, 0.0, 5e4, {}};
  SolverSetup setup;
  setup.params.geometry = Geometry::three_d;
  setup.params.spacing = dx;
  setup.params.gravity_x = g * std::sin(th);
  setup.params.gravity_y = -g * std::cos(th);
  setup.materials = {m};
  Wall3 floor;
  floor.name = "floor";
  floor.friction = mu;
  setup.walls_3d = {floor};
  setup.domain = {-0.05, 0.3, -0.05, 0.1, -0.05, 0.07};
  Particles p = cuboid(0.02, 0.02, 0.02, dx, m);
  test::set_lithostatic(p, 0.02, 0.5, g * std::cos(th));
  const double weight = mass_of(p) * g;
  Solver3 solver(setup, std::move(p));
  auto centre = [&] {
    double s = 0.0;
    for (double x : solver.particles().x)
      s += x;
    return s / static_cast<double>(solver.particles().size());
  };
  // Least squares of x̄ against (1, t, t²/2) after the first 20 ms (settling).
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  double normal = 0.0, drag = 0.0, base = 0.0;
  int samples = 0;
  while (solver.time() < 0.1) {
    solver.step();
    const double t = solver.time();
    if (t < 0.02 || solver.step_count() % 10 != 0)
      continue;
    const Eigen::Vector3d b(1.0, t, 0.5 * t * t);
    a += b * b.transpose();
    rhs += b * centre();
    const auto loads = solver.wall_loads();
    normal += -loads.force[0].y();
    drag += loads.force[0].x();
    base += loads.base;
    ++samples;
  }
  normal /= samples;
  drag /= samples;
  base /= samples;
  // The floor's loads (the CSV's wall forces and base_load): the weight's normal part
  // pressing on it, μ times that dragging it down the slope, and the floor, facing up,
  // carries all of it as its base load.
  INFO("floor: normal " << normal << " N (weight cos theta " << weight * std::cos(th)
                        << "), drag " << drag << " N, base load " << base << " N");
  CHECK(normal == Approx(weight * std::cos(th)).epsilon(0.05));
  CHECK(drag / normal == Approx(mu).epsilon(0.05));
  CHECK(base == Approx(normal).epsilon(1e-9));
  const double fitted = a.ldlt().solve(rhs)(2);
  const double expected = g * (std::sin(th) - mu * std::cos(th));
  INFO("a = " << fitted << " m/s^2, g (sin - mu cos) = " << expected);
  CHECK(fitted == Approx(expected).epsilon(0.04));
  double z_spread = 0.0;  // nothing drives the block sideways
  for (double vz : solver.particles().vz)
    z_spread = std::max(z_spread, std::abs(vz));
  CHECK(z_spread < 1e-3);
}

// A moving wall (walls3d.h): a floor that starts moving under a block drags it with
// Coulomb's friction, a = μ g relative to the floor, until the block moves with the
// floor; the friction acts on the slip relative to the wall, not on the block's own
// velocity. The block is the incline test's (cohesive, moduli × 0.1). Measured at dx
// 2.5 mm: 3.027 m/s² against μ g = 2.943 (+2.9 %: the particle-wise friction caps add
// up to a little more than μ times the load, docs/sph.md "Walls"; the incline's −3.0 %
// is the same bound), then 0.29999 m/s with the floor's 0.3 m/s. A free-slip floor
// (μ = 0) leaves the block at rest: at most 0.11 mm/s.
TEST_CASE("a 3-D floor that moves drags a block at mu g until it moves with it",
          "[sph][3d]") {
  const double dx = 0.0025, g = 9.81, speed = 0.3;
  Material m = test::sand(30.0, 0.1);
  m.model = DruckerPrager{30.0, 0.0, 5e4, {}};
  auto run = [&](double mu, double until, auto&& on_step) {
    SolverSetup setup;
    setup.params.geometry = Geometry::three_d;
    setup.params.spacing = dx;
    setup.params.gravity_y = -g;
    setup.materials = {m};
    Wall3 floor;
    floor.name = "belt";
    floor.friction = mu;
    // Up to speed within 6 ms, then at 0.3 m/s to the end of the run.
    floor.motion.direction = {1.0, 0.0, 0.0};
    floor.motion.passes = {{0.01, 0.06, speed, 50.0}};
    setup.walls_3d = {floor};
    setup.domain = {-0.05, 0.15, -0.05, 0.1, -0.05, 0.07};
    Particles p = cuboid(0.02, 0.02, 0.02, dx, m);
    test::set_lithostatic(p, 0.02, 0.5, g);
    Solver3 solver(setup, std::move(p));
    while (solver.time() < until) {
      solver.step();
      on_step(solver);
    }
    return solver.particles();
  };
  auto mean_vx = [](const Particles& p) {
    double s = 0.0;
    for (double v : p.vx)
      s += v;
    return s / static_cast<double>(p.size());
  };
  SECTION("with friction") {
    const double mu = 0.3;
    // Least squares of the mean vx against (1, t) while the block slips (t in
    // 0.03–0.09 s; it reaches the floor's speed at about 0.11 s).
    Eigen::Matrix2d a = Eigen::Matrix2d::Zero();
    Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
    const Particles end = run(mu, 0.2, [&](const Solver3& s) {
      const double t = s.time();
      if (t < 0.03 || t > 0.09 || s.step_count() % 10 != 0)
        return;
      const Eigen::Vector2d b(1.0, t);
      a += b * b.transpose();
      rhs += b * mean_vx(s.particles());
    });
    const double fitted = a.ldlt().solve(rhs)(1);
    INFO("a = " << fitted << " m/s^2, mu g = " << mu * g);
    CHECK(fitted == Approx(mu * g).epsilon(0.04));
    INFO("block at " << mean_vx(end) << " m/s with the floor at " << speed);
    CHECK(mean_vx(end) == Approx(speed).epsilon(0.01));
    double vy = 0.0;
    for (double v : end.vy)
      vy = std::max(vy, std::abs(v));
    CHECK(vy < 0.01);  // the block stays on the floor
  }
  SECTION("free slip") {
    const Particles end = run(0.0, 0.1, [](const Solver3&) {});
    double v = 0.0;
    for (std::size_t i = 0; i < end.size(); ++i)
      v = std::max(v, std::abs(end.vx[i]));
    INFO("fastest vx " << v << " m/s");
    CHECK(v < 1e-3);
  }
}

// A plane pusher (moving) between a floor and two side walls (fixed, listed after it):
// the edges where the pusher meets the side walls are covered once, by the side walls'
// dummies. When the pusher's solid buried the side walls' dummies behind it while its
// own dummies behind the side walls were dropped, those edges had none, and the particle
// in the corner of pusher, floor and side wall started with 5.85 m/s² toward the pusher
// and the side wall (0.24 now, as in each two-wall edge: 0.32 in 2-D too). The push then
// goes on without a particle found behind a wall.
TEST_CASE("a 3-D pusher meeting fixed side walls leaves no edge without dummies", "[sph][3d]") {
  const double dx = 0.005;
  SolverSetup setup;
  setup.params.geometry = Geometry::three_d;
  setup.params.spacing = dx;
  setup.params.gravity_y = -9.81;
  setup.materials = {test::sand(30.0, 0.01)};
  auto plane = [](const char* name, Eigen::Vector3d point, Eigen::Vector3d normal, double mu) {
    Wall3 w;
    w.name = name;
    w.shape = Wall3::Shape::plane;
    w.point = point;
    w.normal = normal;
    w.friction = mu;
    return w;
  };
  Wall3 pusher = plane("pusher", {0.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, 0.6);
  pusher.motion.direction = {1.0, 0.0, 0.0};
  pusher.motion.passes = {{0.0, 0.05, 0.1, 2.0}};
  setup.walls_3d = {plane("floor", {0.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, 0.6), pusher,
                    plane("front", {0.0, 0.0, 0.0}, {0.0, 0.0, 1.0}, 0.0),
                    plane("back", {0.0, 0.0, 0.04}, {0.0, 0.0, -1.0}, 0.0)};
  setup.domain = {-0.02, 0.15, -0.02, 0.06, -0.02, 0.06};
  Particles p = cuboid(0.08, 0.04, 0.04, dx, setup.materials[0]);
  test::set_lithostatic(p, 0.04, 0.5);
  Solver3 solver(setup, std::move(p));
  const Particles& start = solver.particles();
  auto nearest = [&](double x, double y, double z) {
    std::size_t best = 0;
    for (std::size_t i = 0; i < start.size(); ++i)
      if (std::hypot(start.x[i] - x, start.y[i] - y, start.z[i] - z) <
          std::hypot(start.x[best] - x, start.y[best] - y, start.z[best] - z))
        best = i;
    return best;
  };
  const std::size_t corner = nearest(0.5 * dx, 0.5 * dx, 0.5 * dx);
  const std::size_t edge = nearest(0.5 * dx, 0.5 * dx, 0.02 - 0.5 * dx);
  INFO("corner a = (" << start.ax[corner] << ", " << start.ay[corner] << ", " << start.az[corner]
                      << "), pusher-floor edge ax " << start.ax[edge]);
  CHECK(std::abs(start.ax[corner]) < 1.0);
  CHECK(std::abs(start.az[corner]) < 1.0);
  CHECK(std::abs(start.ax[edge]) < 1.0);
  while (solver.time() < 0.15)
    solver.step();
  CHECK(solver.wall_corrections() == 0);
  for (std::size_t i = 0; i < solver.particles().size(); ++i)
    REQUIRE(solver.particles().x[i] > wall_displacement(pusher.motion, solver.time()).x());
}

// A compression pulse in a bar confined by a frictionless box (uniaxial strain) travels
// at the P-wave speed sqrt((K + 4G/3)/ρ), as in 2-D (elastic_wave_test), within 3 %.
// Measured at dx 2 mm (6 × 6 particles across): 122.9 m/s against 125.7 (−2.2 %).
TEST_CASE("3-D elastic compression pulse travels at sqrt((K + 4G/3)/rho)", "[sph][3d]") {
  const double dx = 2e-3, length = 0.3, side = 0.012;
  Material m;
  m.density = 1540.0;
  m.elastic = {15e6, 7e6};
  m.model = DruckerPrager{30.0, 0.0, 1e9, {}};  // cohesion large enough to stay elastic
  const double c = sound_speed(m);
  SolverSetup setup = box_setup(dx, m, side, 0.0);
  setup.walls_3d[0].max = {length, side, side};
  setup.domain = {-0.05, length + 0.05, -0.05, side + 0.05, -0.05, side + 0.05};
  setup.params.gravity_y = 0.0;
  setup.params.artificial_stress = 0.0;
  Particles p = cuboid(length, side, side, dx, m);
  // A right-going pulse v = v0 exp(−((x − x0)/w)²) with σ_xx = −ρ c v (a simple wave).
  const double v0 = 0.01, x0 = 0.06, w = 0.015;
  const double modulus = m.elastic.p_wave_modulus(),
               lateral = m.elastic.bulk_modulus - 2.0 * m.elastic.shear_modulus / 3.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double v = v0 * std::exp(-std::pow((p.x[i] - x0) / w, 2));
    const double strain = -v / c;
    p.vx[i] = v;
    p.sxx[i] = modulus * strain;
    p.syy[i] = p.szz[i] = lateral * strain;
    p.density[i] = m.density * (1.0 - strain);
  }
  Solver3 solver(setup, std::move(p));
  // The peak of vx along the bar's central line of particles (a parabola through the
  // largest value and its neighbours).
  const double centre = (std::floor(0.5 * side / dx) + 0.5) * dx;
  auto peak = [&] {
    const Particles& q = solver.particles();
    std::map<long, double> line;
    for (std::size_t i = 0; i < q.size(); ++i)
      if (std::abs(q.y[i] - centre) < 0.5 * dx && std::abs(q.z[i] - centre) < 0.5 * dx)
        line[std::lround(q.x[i] / dx - 0.5)] = q.vx[i];
    auto best = line.begin();
    for (auto it = line.begin(); it != line.end(); ++it)
      if (it->second > best->second)
        best = it;
    const double left = line.count(best->first - 1) ? line[best->first - 1] : 0.0;
    const double right = line.count(best->first + 1) ? line[best->first + 1] : 0.0;
    const double x = (static_cast<double>(best->first) + 0.5) * dx;
    const double denom = left - 2.0 * best->second + right;
    return denom != 0.0 ? x + 0.5 * dx * (left - right) / denom : x;
  };
  while (solver.time() < 0.05 / c)
    solver.step();
  const double t1 = solver.time(), x1 = peak();
  while (solver.time() < 0.2 / c)
    solver.step();
  const double measured = (peak() - x1) / (solver.time() - t1);
  INFO("c = " << c << " m/s, measured " << measured << " m/s");
  CHECK(measured == Approx(c).epsilon(0.03));
}

// What a camera sees of the walls through a glass wall z = z0 (walls3d.h).
TEST_CASE("3-D walls traced on a plane section", "[sph][3d]") {
  const Box3 box{{-0.1, -0.1, -0.1}, {0.2, 0.3, 0.1}};
  const Eigen::Vector3d still(0.0, 0.0, 0.0);
  Wall3 floor;  // y = 0, the material above
  auto traces = section_traces(floor, still, 0.0, box);
  REQUIRE(traces.size() == 1);
  REQUIRE(traces[0].size() == 2);
  CHECK(std::min(traces[0][0].x(), traces[0][1].x()) == Approx(-0.1));
  CHECK(std::max(traces[0][0].x(), traces[0][1].x()) == Approx(0.2));
  CHECK(std::abs(traces[0][0].y()) < 1e-15);
  // Moved by (0.01, 0.02, 0.5): the trace moves in the plane, z does not matter.
  traces = section_traces(floor, {0.01, 0.02, 0.5}, 0.0, box);
  REQUIRE(traces.size() == 1);
  CHECK(traces[0][0].y() == Approx(0.02));
  Wall3 glass;  // the glass itself has no trace
  glass.normal = {0.0, 0.0, 1.0};
  glass.point = {0.0, 0.0, -0.05};
  CHECK(section_traces(glass, still, 0.0, box).empty());

  Wall3 container;
  container.shape = Wall3::Shape::box;
  container.min = {0.0, 0.0, 0.0};
  container.max = {0.1, 1.0, 0.1};  // open above the domain
  traces = section_traces(container, still, 0.05, box);
  // The floor and the right side up to the domain's top; the left side down from it.
  REQUIRE(traces.size() == 2);
  CHECK(traces[0].size() == 3);
  CHECK(traces[0][2].y() == Approx(0.3));
  CHECK(traces[1].size() == 2);
  CHECK(traces[1][1].x() == 0.0);
  CHECK(section_traces(container, still, 0.15, box).empty());

  Wall3 tube;
  tube.shape = Wall3::Shape::cylinder;
  tube.radius = 0.05;
  tube.y_min = 0.0;
  tube.y_max = 0.2;
  traces = section_traces(tube, still, 0.03, box);
  REQUIRE(traces.size() == 2);
  for (const auto& t : traces) {
    CHECK(std::abs(t[0].x()) == Approx(0.04));  // √(0.05² − 0.03²)
    CHECK(t.front().x() == t.back().x());
  }
  Wall3 hopper;
  hopper.shape = Wall3::Shape::cone;
  hopper.radius = 0.01;
  hopper.half_angle_deg = 45.0;
  hopper.y_min = 0.0;
  hopper.y_max = 0.05;
  traces = section_traces(hopper, still, 0.0, box, 11);
  REQUIRE(traces.size() == 2);
  for (const auto& t : traces) {
    REQUIRE(t.size() == 11);
    for (const auto& q : t)
      CHECK(std::abs(q.x()) == Approx(0.01 + q.y()));
  }
}

// A box with the material around it (a solid block: a plate, a shoe's wall) is the
// material-inside box turned inside out; its dummies lie inside it, each nearest to one
// face, and a material block resting on it loads it with its weight (measured: 0.1179 N
// against 0.1209 N, −2.5 %, dx 2 mm, 10 particles across).
TEST_CASE("a 3-D solid block is the inside-out box", "[sph][3d]") {
  Wall3 container;
  container.shape = Wall3::Shape::box;
  container.min = {0.0, -0.01, 0.0};
  container.max = {0.04, 0.0, 0.03};
  Wall3 block = container;
  block.material_inside = false;
  for (const Eigen::Vector3d& p :
       {Eigen::Vector3d(0.01, -0.002, 0.01), Eigen::Vector3d(0.05, 0.01, -0.02),
        Eigen::Vector3d(0.02, 0.004, 0.015), Eigen::Vector3d(-0.001, -0.005, 0.03)}) {
    const SurfaceDistance a = surface_distance(container, p), b = surface_distance(block, p);
    CHECK(b.distance == -a.distance);
    CHECK((b.normal + a.normal).norm() == 0.0);
  }
  const std::vector<WallPoint3> dummies = make_wall_points(block, 0, 0.002, 3, {});
  CHECK(dummies.size() == 20 * 5 * 15);  // every lattice point: 10 mm is within 3 dx of a face
  for (const WallPoint3& q : dummies)
    CHECK(surface_distance(block, {q.x, q.y, q.z}).distance < 0.0);
  CHECK_FALSE(std::any_of(dummies.begin(), dummies.end(), [](const WallPoint3& q) {
    return q.corner;
  }));

  // A strong block at rest on it, at stiffness x 0.1, undamped for 0.05 s: the load
  // on the solid block is the weight.
  const double dx = 0.002, g = 9.81;
  Material m = test::sand(30.0, 0.1);
  m.model = DruckerPrager{30.0, 0.0, 5e4, {}};
  SolverSetup setup;
  setup.params.geometry = Geometry::three_d;
  setup.params.spacing = dx;
  setup.materials = {m};
  setup.walls_3d = {block};
  setup.domain = {-0.05, 0.09, -0.05, 0.1, -0.05, 0.08};
  Particles p = cuboid(0.02, 0.02, 0.02, dx, m);
  for (double& x : p.x)
    x += 0.01;
  for (double& z : p.z)
    z += 0.005;
  test::set_lithostatic(p, 0.02, 0.5, g);
  const double weight = mass_of(p) * g;
  Solver3 solver(setup, std::move(p));
  while (solver.time() < 0.05)
    solver.step();
  const double load = -solver.wall_loads().force[0].y();
  INFO("load " << load << " N against the weight " << weight << " N");
  CHECK(load == Approx(weight).epsilon(0.05));
  CHECK(solver.wall_corrections() == 0);
}
