// Particle-steps per second of the SPH solver on the column collapse (Drucker–Prager
// sand, cubic spline, h/dx 1.2), whole steps: neighbour search, stress update,
// integration, walls. Prints figures; never fails on time.
//
//   sph_bench [--threads 1,2] [--particles 5000,20000,80000,320000] [--steps N]
//             [--geometry plane_strain|axisymmetric|3d]
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <sstream>
#include <string>
#include <vector>

#include "grainflow/sph/solver.h"
#include "grainflow/sph/solver3d.h"

using namespace grainflow::sph;

namespace {

std::vector<long> parse_list(const char* text) {
  std::vector<long> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ','))
    out.push_back(std::atol(item.c_str()));
  return out;
}

// Sand: Drucker–Prager φ 30°, moduli × 0.01.
Material bench_material() {
  Material m;
  m.density = 1540.0;
  m.elastic = {15e6 * 0.01, 7e6 * 0.01};
  m.model = DruckerPrager{30.0, 0.0, 0.0, {}};
  return m;
}

// A column of aspect ratio 2 (height 2 × width) with `target` particles, released at t = 0
// against a back wall on a floor long enough for the runout; axisymmetric: a cylinder of
// that radius, the back wall its axis (frictionless), the floor through the axis.
Solver make_column(long target, bool axisymmetric) {
  const double width = 0.1;
  const long nx = std::lround(std::sqrt(static_cast<double>(target) / 2.0));
  const double dx = width / static_cast<double>(nx);
  const long ny = 2 * nx;
  const Material m = bench_material();
  SolverSetup setup;
  setup.params.spacing = dx;
  setup.materials = {m};
  Wall wall;
  wall.points = {{0.0, 0.3}, {0.0, 0.0}, {0.6, 0.0}};
  wall.friction = 0.6;
  setup.walls = {wall};
  if (axisymmetric) {
    setup.params.geometry = Geometry::axisymmetric;
    Wall axis, floor;
    axis.points = {{0.0, 0.3}, {0.0, 0.0}};
    axis.friction = 0.0;
    floor.points = {{-8.0 * dx, 0.0}, {0.6, 0.0}};
    floor.friction = 0.6;
    setup.walls = {axis, floor};
  }
  setup.domain = {-0.1, 0.7, -0.1, 0.4};
  Particles p;
  const double nu = m.elastic.poisson_ratio(), k0 = nu / (1.0 - nu);
  for (long j = 0; j < ny; ++j)
    for (long i = 0; i < nx; ++i) {
      const double x = (static_cast<double>(i) + 0.5) * dx, y = (static_cast<double>(j) + 0.5) * dx;
      const double ring = axisymmetric ? 2.0 * 3.141592653589793 * x : 1.0;
      p.add(x, y, m.density * dx * dx * ring, m.density, 0, j * nx + i);
      const double sv = -m.density * 9.81 * (static_cast<double>(ny) * dx - y);
      p.syy.back() = sv;
      p.sxx.back() = p.szz.back() = k0 * sv;
    }
  return Solver(setup, std::move(p));
}

// 3-D: a square column of height 2 × width with `target` particles on a floor plane,
// against a back plane, released at t = 0.
Solver3 make_column_3d(long target) {
  const double width = 0.1;
  const long nx = std::lround(std::cbrt(static_cast<double>(target) / 2.0));
  const double dx = width / static_cast<double>(nx);
  const long ny = 2 * nx;
  const Material m = bench_material();
  SolverSetup setup;
  setup.params.geometry = Geometry::three_d;
  setup.params.spacing = dx;
  setup.materials = {m};
  Wall3 floor, back;
  floor.name = "floor";
  back.name = "back";
  back.normal = {1.0, 0.0, 0.0};
  setup.walls_3d = {floor, back};
  setup.domain = {-0.05, 0.6, -0.05, 0.3, -0.3, 0.4};
  Particles p;
  p.dim = 3;
  const double nu = m.elastic.poisson_ratio(), k0 = nu / (1.0 - nu);
  for (long k = 0; k < nx; ++k)
    for (long j = 0; j < ny; ++j)
      for (long i = 0; i < nx; ++i) {
        const double x = (static_cast<double>(i) + 0.5) * dx;
        const double y = (static_cast<double>(j) + 0.5) * dx;
        const double z = (static_cast<double>(k) + 0.5) * dx;
        p.add(x, y, z, m.density * dx * dx * dx, m.density, 0, (k * ny + j) * nx + i);
        const double sv = -m.density * 9.81 * (static_cast<double>(ny) * dx - y);
        p.syy.back() = sv;
        p.sxx.back() = p.szz.back() = k0 * sv;
      }
  return Solver3(setup, std::move(p));
}

template <class S>
void measure(S& solver, long t, long steps) {
  const long n = static_cast<long>(solver.particles().size());
  const long run = steps > 0 ? steps : std::max(20L, 40000000L / n);
  for (int k = 0; k < 5; ++k)
    solver.step();  // warm-up (first sort, caches)
  const auto t0 = std::chrono::steady_clock::now();
  const std::clock_t c0 = std::clock();
  for (long k = 0; k < run; ++k)
    solver.step();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  const double work = static_cast<double>(solver.particles().size()) * static_cast<double>(run);
  std::printf("%10zu %8ld %8ld %14.3f %16.3f %12zu %10.1f\n", solver.particles().size(), t, run,
              work / s / 1e6, work / cpu / 1e6, solver.bytes_per_particle(),
              solver.mean_neighbours());
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<long> threads{1, 2}, sizes{5000, 20000, 80000, 320000};
  long steps = 0;
  bool axisymmetric = false, three_d = false;
  for (int a = 1; a + 1 < argc; a += 2) {
    const std::string key = argv[a];
    if (key == "--threads")
      threads = parse_list(argv[a + 1]);
    if (key == "--particles")
      sizes = parse_list(argv[a + 1]);
    if (key == "--steps")
      steps = std::atol(argv[a + 1]);
    if (key == "--geometry") {
      axisymmetric = std::string(argv[a + 1]) == "axisymmetric";
      three_d = std::string(argv[a + 1]) == "3d";
    }
  }
  std::printf("# SPH column collapse, Drucker-Prager, cubic spline h/dx 1.2, %s\n",
              three_d ? "3-D" : axisymmetric ? "axisymmetric" : "plane strain");
  // Wall-clock rate, and the rate per CPU second of this process (all its threads): on
  // a shared machine the second one is the better measure of the code itself.
  std::printf("%10s %8s %8s %14s %16s %12s %10s\n", "particles", "threads", "steps",
              "Mpart-steps/s", "Mpart-steps/CPU-s", "bytes/part", "neighbours");
  for (long n : sizes) {
    for (long t : threads) {
      omp_set_num_threads(static_cast<int>(t));
      if (three_d) {
        Solver3 solver = make_column_3d(n);
        measure(solver, t, steps);
      } else {
        Solver solver = make_column(n, axisymmetric);
        measure(solver, t, steps);
      }
    }
  }
  return 0;
}
