#pragma once
// The parts of a solver step that depend on the geometry only through the number of
// space dimensions D (private to sph/src): written once for D = 2 (Solver: plane strain
// and axisymmetry) and D = 3 (Solver3). Each sums its components in the order x, y, z,
// the order both solvers used before they shared this code, so a 2-D run and a 3-D run
// give the same bits they gave then.
//
// Threading: free functions and small value types; the loops over particles are OpenMP
// loops that write only their own particle (the reductions are exact: max, min, or'd
// flags), so their results do not depend on the thread count.
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "grainflow/sph/cell_list.h"
#include "grainflow/sph/drucker_prager.h"
#include "grainflow/sph/material.h"
#include "grainflow/sph/particles.h"
#include "grainflow/sph/solver.h"
#include "grainflow/sph/stress.h"

namespace grainflow::sph::steps {

// The particle arrays of the D Cartesian components (y is up in every geometry; z is
// there in 3-D only).
template <int D>
struct Axes {
  static_assert(D == 2 || D == 3, "the solvers run in two or three dimensions");
  using Vector = Eigen::Matrix<double, D, 1>;

  template <class P>
  static auto position(P& p) {
    return pick(p.x, p.y, p.z);
  }
  template <class P>
  static auto velocity(P& p) {
    return pick(p.vx, p.vy, p.vz);
  }
  template <class P>
  static auto acceleration(P& p) {
    return pick(p.ax, p.ay, p.az);
  }

 private:
  // The data of the arrays x, y (and z in 3-D); const where the particles are.
  template <class Array>
  static auto pick(Array& x, Array& y, Array& z) {
    if constexpr (D == 2)
      return std::array{x.data(), y.data()};
    else
      return std::array{x.data(), y.data(), z.data()};
  }
};

// The cell list of D dimensions (cell_list.h).
template <int D>
using Cells = std::conditional_t<D == 2, CellList, CellList3>;

// Re-sorts the particles by the cells of `cells` (side `cell_size`), so that neighbours
// are close in memory; the cell list is left binned on the sorted-from order.
template <int D>
void sort_by_cell(Cells<D>& cells, Particles& p, double cell_size) {
  const auto x = Axes<D>::position(std::as_const(p));
  if constexpr (D == 2)
    cells.build(x[0], x[1], p.size(), cell_size);
  else
    cells.build(x[0], x[1], x[2], p.size(), cell_size);
  p.permute(cells.order());
}

// |v|² of particle i, summed x, y, z.
template <int D, class Components>
double squared_norm(const Components& v, std::size_t i) {
  double s = v[0][i] * v[0][i];
  for (int d = 1; d < D; ++d)
    s += v[d][i] * v[d][i];
  return s;
}

// The first half of a kick-drift-kick leapfrog step: v += a Δt/2, then x += v Δt.
template <int D>
void kick_drift(Particles& p, double half, double dt) {
  const auto x = Axes<D>::position(p);
  const auto v = Axes<D>::velocity(p);
  const auto a = Axes<D>::acceleration(p);
  const auto n = static_cast<std::ptrdiff_t>(p.size());
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    for (int d = 0; d < D; ++d)
      v[d][i] += half * a[d][i];
    for (int d = 0; d < D; ++d)
      x[d][i] += dt * v[d][i];
  }
}

// The closing kick: v += a Δt/2 with the new accelerations.
template <int D>
void kick(Particles& p, double half) {
  const auto v = Axes<D>::velocity(p);
  const auto a = Axes<D>::acceleration(p);
  const auto n = static_cast<std::ptrdiff_t>(p.size());
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    for (int d = 0; d < D; ++d)
      v[d][i] += half * a[d][i];
  }
}

// The CFL step Δt = C h / max(c + |v|) over the particles (c of each one's material);
// with no particles, or all at rest in materials without stiffness, the largest c.
template <int D>
double cfl_step(const Particles& p, const std::vector<double>& sound_speed, double cfl, double h) {
  const auto v = Axes<D>::velocity(p);
  double rate = 0.0;
  const auto n = static_cast<std::ptrdiff_t>(p.size());
#pragma omp parallel for schedule(static) reduction(max : rate)
  for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    const double speed = std::sqrt(squared_norm<D>(v, i));
    rate = std::max(rate, sound_speed[static_cast<std::size_t>(p.material[i])] + speed);
  }
  if (rate <= 0.0)
    for (double c : sound_speed)
      rate = std::max(rate, c);
  return cfl * h / rate;
}

// In index order: the same sum for any thread count.
inline double total_mass(const Particles& p) {
  double m = 0.0;
  for (double mi : p.mass)
    m += mi;
  return m;
}

template <int D>
double kinetic_energy(const Particles& p) {
  const auto v = Axes<D>::velocity(p);
  double e = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    e += 0.5 * p.mass[i] * squared_norm<D>(v, i);
  return e;
}

// The mean of a per-particle count (0 for no particles).
inline double mean_count(const std::vector<std::uint32_t>& count) {
  if (count.empty())
    return 0.0;
  double sum = 0.0;
  for (std::uint32_t c : count)
    sum += c;
  return sum / static_cast<double>(count.size());
}

// What both solvers keep per material: the Drucker–Prager cone (unused for Krieg), the
// CFL sound speed and the density floor (solver.h).
struct MaterialTable {
  std::vector<DruckerPragerCoefficients> cone;
  std::vector<double> sound_speed, min_density;

  MaterialTable() = default;
  MaterialTable(const std::vector<Material>& materials, double min_density_ratio) {
    for (const Material& m : materials) {
      const auto* dp = std::get_if<DruckerPrager>(&m.model);
      cone.push_back(dp ? cone_coefficients(*dp) : DruckerPragerCoefficients{});
      sound_speed.push_back(sph::sound_speed(m));
      min_density.push_back(min_density_ratio * m.density);
    }
  }
};

// The density after the step, ρ + Δt dρ/dt, held at the density floor (solver.h): a
// particle whose neighbourhood opens up is a grain leaving the others, not material
// growing looser than its loosest packing. Run after the loop that computed the rates,
// which reads the neighbours' densities.
inline void advance_density(Particles& p, const double* rate, double dt,
                            const std::vector<double>& min_density) {
  const auto n = static_cast<std::ptrdiff_t>(p.size());
  const std::int32_t* mat = p.material.data();
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    p.density[i] =
        std::max(p.density[i] + dt * rate[i], min_density[static_cast<std::size_t>(mat[i])]);
  }
}

// The stress components a D-dimensional run carries: xx, yy, xy and the out-of-plane (or
// hoop) zz; in 3-D also xz and yz.
template <int D>
Stress stress_of(const Particles& p, std::size_t i) {
  if constexpr (D == 2)
    return {p.sxx[i], p.syy[i], p.sxy[i], p.szz[i]};
  else
    return {p.sxx[i], p.syy[i], p.sxy[i], p.szz[i], p.sxz[i], p.syz[i]};
}

template <int D>
void store_stress(Particles& p, std::size_t i, const Stress& s) {
  p.sxx[i] = s.xx;
  p.syy[i] = s.yy;
  p.sxy[i] = s.xy;
  p.szz[i] = s.zz;
  if constexpr (D == 3) {
    p.sxz[i] = s.xz;
    p.syz[i] = s.yz;
  }
}

template <int D>
void store_state(Particles& p, std::size_t i, const MaterialState& state, const Stress& s) {
  store_stress<D>(p, i, s);
  p.volumetric_strain[i] = state.volumetric_strain;
  p.volumetric_strain_min[i] = state.volumetric_strain_min;
  p.plastic_strain[i] = state.plastic_strain;
}

inline MaterialState material_state(const Particles& p, std::size_t i) {
  return {p.volumetric_strain[i], p.volumetric_strain_min[i], p.plastic_strain[i]};
}

// A free grain (solver.h) carries no stress and holds its density. A Krieg grain's
// volumetric strain goes to where its unloading line reaches zero pressure, so that it
// does not regain its former pressure on landing.
template <int D>
void release_free_grain(const Material& material, Particles& p, std::size_t i) {
  MaterialState state = material_state(p, i);
  Stress s;
  release_stress(material, state, s);
  store_stress<D>(p, i, s);
  p.volumetric_strain[i] = state.volumetric_strain;
}

// Removes the particles for which inside(i) holds (the outlets' boxes), adding their
// mass to `discharged_mass` in index order; returns whether any went. Most steps remove
// nothing: the look is parallel, the removal in order only then.
template <class Inside>
bool remove_particles(Particles& p, Inside&& inside, double& discharged_mass) {
  const auto n = static_cast<std::ptrdiff_t>(p.size());
  bool any = false;
#pragma omp parallel for schedule(static) reduction(|| : any)
  for (std::ptrdiff_t ii = 0; ii < n; ++ii)
    any = any || inside(static_cast<std::size_t>(ii));
  if (!any)
    return false;
  std::vector<std::uint8_t> keep(p.size(), 1);
  for (std::size_t i = 0; i < p.size(); ++i)
    if (inside(i)) {
      keep[i] = 0;
      discharged_mass += p.mass[i];
    }
  p.compact(keep);
  return true;
}

inline std::runtime_error failure(const std::string& what, double t, std::int64_t id) {
  std::ostringstream out;
  out << what << " (particle " << id << ", t = " << t << " s)";
  return std::runtime_error(out.str());
}

// Throws for the first particle in index order (whatever the thread count) whose state
// is not finite or that left the domain (it escaped every wall).
template <int D>
void check_domain(const Particles& p, const Domain& domain, double time) {
  const auto x = Axes<D>::position(p);
  const auto v = Axes<D>::velocity(p);
  const double lo[3] = {domain.x_min, domain.y_min, domain.z_min};
  const double hi[3] = {domain.x_max, domain.y_max, domain.z_max};
  auto finite = [&](std::size_t i) {
    bool ok = std::isfinite(p.sxx[i]) && std::isfinite(p.syy[i]) && std::isfinite(p.szz[i]) &&
              std::isfinite(p.density[i]);
    for (int d = 0; d < D; ++d)
      ok = ok && std::isfinite(x[d][i]) && std::isfinite(v[d][i]);
    return ok;
  };
  const auto n = static_cast<std::ptrdiff_t>(p.size());
  std::ptrdiff_t first = n;
#pragma omp parallel for schedule(static) reduction(min : first)
  for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    bool inside = true;
    for (int d = 0; d < D; ++d)
      inside = inside && x[d][i] >= lo[d] && x[d][i] <= hi[d];
    if (!inside || !finite(i))
      first = std::min(first, ii);
  }
  if (first == n)
    return;
  const auto i = static_cast<std::size_t>(first);
  if (!finite(i))
    throw failure("the state became non-finite", time, p.id[i]);
  throw failure("a particle left the domain: the walls do not contain the material", time, p.id[i]);
}

// The Coulomb friction of the walls on a particle (solver.h): against its slip relative to
// the walls, at most μ times the normal wall force, and never more than stops the slip
// within the step. From the sums over its wall neighbours with their kernel weights W:
// a_wall the pair terms' acceleration, normal_sum Σ n W, friction_sum Σ μ W,
// wall_velocity_sum Σ v_wall W, weight Σ W.
template <int D>
typename Axes<D>::Vector coulomb_friction(const typename Axes<D>::Vector& a_wall,
                                          const typename Axes<D>::Vector& normal_sum,
                                          double friction_sum,
                                          const typename Axes<D>::Vector& velocity,
                                          const typename Axes<D>::Vector& wall_velocity_sum,
                                          double weight, double dt) {
  using Vector = typename Axes<D>::Vector;
  const double nn = normal_sum.norm();
  if (!(weight > 0.0) || !(nn > 0.0))
    return Vector::Zero();
  const Vector normal = normal_sum / nn;
  const double a_n = a_wall.dot(normal);
  const Vector rel = velocity - wall_velocity_sum / weight;
  const Vector slip = rel - rel.dot(normal) * normal;
  const double speed = slip.norm();
  if (!(a_n > 0.0) || !(speed > 0.0))
    return Vector::Zero();
  const double a_f = std::min(friction_sum / weight * a_n, speed / dt);
  return -a_f * slip / speed;
}

// The walls' loads (Solver::wall_loads, Solver3::wall_loads), in particle order on one
// thread: every particle of the bulk with wall points in its support books the reaction
// of its wall pair forces on their walls (−m a) and, for the points facing up (normal
// within 45° of +y), adds m a_y to the base load (the downward force on the floors); the
// reaction of its Coulomb friction is shared among its wall points by their kernel
// weights, so that a particle over the edge between two walls loads both. `rows` are the
// particles' wall rows (offset, count, index, w), `points` the wall points (wall, ny),
// `bulk(i)` whether particle i carries stress, and `term(i, on_pair)` evaluates its wall
// term, calling on_pair(point, acceleration) for each pair, and returns its friction.
template <int D, class Rows, class Points, class Bulk, class Term>
void book_wall_loads(std::size_t n, const std::vector<double>& mass, const Rows& rows,
                     const Points& points, Bulk&& bulk, Term&& term,
                     std::vector<typename Axes<D>::Vector>& force, double& base) {
  using Vector = typename Axes<D>::Vector;
  const auto facing_up = [&](std::uint32_t k) { return points[k].ny > std::sqrt(0.5); };
  for (std::size_t i = 0; i < n; ++i) {
    if (rows.count[i] == 0 || !bulk(i))
      continue;
    const double m = mass[i];
    const Vector friction = term(i, [&](std::uint32_t k, const Vector& a) {
      force[static_cast<std::size_t>(points[k].wall)] -= m * a;
      if (facing_up(k))
        base += m * a.y();
    });
    const std::size_t begin = rows.offset[i], end = begin + rows.count[i];
    double weight = 0.0;
    for (std::size_t q = begin; q < end; ++q)
      weight += rows.w[q];
    if (!(weight > 0.0) || friction.isZero(0.0))
      continue;
    for (std::size_t q = begin; q < end; ++q) {
      const std::uint32_t k = rows.index[q];
      const double share = m * rows.w[q] / weight;
      force[static_cast<std::size_t>(points[k].wall)] -= share * friction;
      if (facing_up(k))
        base += share * friction.y();
    }
  }
}

}  // namespace grainflow::sph::steps
