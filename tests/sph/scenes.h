#pragma once
// Small hand-built scenes for the solver's physics tests (the scenario files are tested
// through the scenario builder separately).
#include <cmath>
#include <vector>

#include "grainflow/sph/scenario.h"
#include "grainflow/sph/solver.h"

namespace grainflow::sph::test {

// A w × h block of particles on a lattice of spacing dx, the first ones dx/2 from
// (x0, y0), at rest with zero stress.
inline Particles lattice_block(double x0, double y0, double w, double h, double dx,
                               const Material& m, int material = 0) {
  Particles p;
  const auto nx = static_cast<long>(std::lround(w / dx));
  const auto ny = static_cast<long>(std::lround(h / dx));
  std::int64_t id = 0;
  for (long j = 0; j < ny; ++j)
    for (long i = 0; i < nx; ++i)
      p.add(x0 + (static_cast<double>(i) + 0.5) * dx, y0 + (static_cast<double>(j) + 0.5) * dx,
            m.density * dx * dx, m.density, material, id++);
  return p;
}

inline Wall polyline(std::vector<Eigen::Vector2d> points, double friction) {
  Wall w;
  w.points = std::move(points);
  w.friction = friction;
  return w;
}

// Sand-like Drucker–Prager material (paper A's sand density, paper C's moduli).
inline Material sand(double phi_deg, double stiffness_scale) {
  Material m;
  m.density = 1540.0;
  m.elastic = {15e6, 7e6};
  m.model = DruckerPrager{phi_deg, 0.0, 0.0, {}};
  return scaled_material(m, stiffness_scale);
}

}  // namespace grainflow::sph::test

namespace grainflow::sph::test {

// Geostatic stress of a layer with its free surface at y = top: σ_yy = −ρ g (top − y),
// σ_xx = σ_zz = k0 σ_yy.
inline void set_lithostatic(Particles& p, double top, double k0, double g = 9.81) {
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double sv = -p.density[i] * g * (top - p.y[i]);
    p.syy[i] = sv;
    p.sxx[i] = k0 * sv;
    p.szz[i] = k0 * sv;
  }
}

// Mass in the gauge region (the die cavity) over its capacity ρ₀ × area.
inline double gauge_fill_ratio(const Particles& p, const Gauge& g) {
  double inside = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.x[i] > g.x_min && p.x[i] < g.x_max && p.y[i] > g.y_min && p.y[i] < g.y_max &&
        (p.dim != 3 || (p.z[i] > g.z_min && p.z[i] < g.z_max)))
      inside += p.mass[i];
  return inside / g.capacity_mass;
}

// No NaN anywhere.
inline bool all_finite(const Particles& p) {
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!std::isfinite(p.x[i]) || !std::isfinite(p.y[i]) || !std::isfinite(p.vx[i]) ||
        !std::isfinite(p.vy[i]) || !std::isfinite(p.sxx[i]) || !std::isfinite(p.syy[i]) ||
        !std::isfinite(p.sxy[i]) || !std::isfinite(p.density[i]))
      return false;
  return true;
}

// Particles inside a wall's body: behind it and within its dummy layers (the kernel
// support). Material may lie further behind an open wall legitimately (the powder left
// in the die behind the passing shoe).
inline std::size_t particles_behind_walls(const Solver& s) {
  std::size_t n = 0;
  const double band = s.kernel().support();
  const Particles& p = s.particles();
  for (const Wall& w : s.setup().walls) {
    const Eigen::Vector2d d = wall_displacement(w.motion, s.time());
    for (std::size_t i = 0; i < p.size(); ++i) {
      const auto pr = polyline_proximity(w.points, Eigen::Vector2d(p.x[i], p.y[i]) - d);
      if (pr.covered && !pr.material_side && pr.distance < band)
        ++n;
    }
  }
  return n;
}

}  // namespace grainflow::sph::test
