#include "grainflow/sph/solver.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "grainflow/common/simd_clones.h"
#include "pair_lanes.h"
#include "pair_terms.h"
#include "particle_steps.h"

namespace grainflow::sph {

namespace {

// Bit of wall w in Solver::beyond_wall_end_; none for w ≥ 64, which the constructor
// allows only for walls that act beyond their ends.
std::uint64_t wall_end_bit(int w) {
  return w < 64 ? std::uint64_t{1} << w : 0;
}

// The material pair sums run over the neighbour lists in lanes of four (pair_lanes.h).
using lanes::Double4;
using lanes::Gather4;
using lanes::kLanes;
using lanes::lane_sum;
using lanes::load4;
using lanes::padded;

// Lᵢ (solver.h) from the material neighbours: l = {∂vx/∂x, ∂vx/∂y, ∂vy/∂x, ∂vy/∂y}.
GRAINFLOW_SIMD_CLONES
void material_velocity_gradient(const double* vx, const double* vy, const double* volume,
                                std::size_t i, const std::uint32_t* index, const double* gx,
                                const double* gy, std::size_t count, double l[4]) {
  const double vxi = vx[i], vyi = vy[i];
  Double4 l00 = {}, l01 = {}, l10 = {}, l11 = {};
  for (std::size_t q = 0; q < count; q += kLanes) {
    Gather4 at;
    std::memcpy(at.j, index + q, sizeof at.j);
    const Double4 gxq = load4(gx + q), gyq = load4(gy + q);
    const Double4 dvx = at(vx) - vxi, dvy = at(vy) - vyi;
    const Double4 vol = at(volume);
    l00 += vol * dvx * gxq;
    l01 += vol * dvx * gyq;
    l10 += vol * dvy * gxq;
    l11 += vol * dvy * gyq;
  }
  l[0] = lane_sum(l00);
  l[1] = lane_sum(l01);
  l[2] = lane_sum(l10);
  l[3] = lane_sum(l11);
}

// What the momentum pair term reads, per particle, and its constants.
struct MomentumFields {
  const double *x, *y, *vx, *vy, *mass, *rho, *sound_speed;
  const double *txx, *tyy, *txy;  // σ/ρ²
  const double *rxx, *ryy, *rxy;  // artificial stress (zero where switched off)
  pair_terms::Viscosity viscosity;
  double inv_wdx;
};

// Σⱼ mⱼ (σᵢ/ρᵢ² + σⱼ/ρⱼ² + (Rᵢ + Rⱼ) fᵢⱼ⁴ − Πᵢⱼ I)·∇ᵢWᵢⱼ over the material neighbours.
GRAINFLOW_SIMD_CLONES
void material_momentum(const MomentumFields& f, std::size_t i, const std::uint32_t* index,
                       const double* gx, const double* gy, const double* w, std::size_t count,
                       double& ax_out, double& ay_out) {
  const double xi = f.x[i], yi = f.y[i], vxi = f.vx[i], vyi = f.vy[i];
  const double txx_i = f.txx[i], tyy_i = f.tyy[i], txy_i = f.txy[i];
  const double rxx_i = f.rxx[i], ryy_i = f.ryy[i], rxy_i = f.rxy[i];
  const double ci = f.sound_speed[i], rho_i = f.rho[i];
  const double minus_half_alpha = -f.viscosity.alpha * 0.5;
  Double4 ax = {}, ay = {};
  for (std::size_t q = 0; q < count; q += kLanes) {
    Gather4 at;
    std::memcpy(at.j, index + q, sizeof at.j);
    const Double4 gxq = load4(gx + q), gyq = load4(gy + q);
    const Double4 dx = xi - at(f.x), dy = yi - at(f.y);
    const Double4 f4 = pair_terms::tensile_factor(load4(w + q), f.inv_wdx);
    Double4 txx = txx_i + at(f.txx) + (rxx_i + at(f.rxx)) * f4;
    Double4 tyy = tyy_i + at(f.tyy) + (ryy_i + at(f.ryy)) * f4;
    const Double4 txy = txy_i + at(f.txy) + (rxy_i + at(f.rxy)) * f4;
    const Double4 approach = (vxi - at(f.vx)) * dx + (vyi - at(f.vy)) * dy;
    const Double4 pi = pair_terms::artificial_viscosity(
        f.viscosity, approach, dx * dx + dy * dy,
        Double4(minus_half_alpha * (ci + at(f.sound_speed))), Double4(rho_i + at(f.rho)));
    txx -= pi;
    tyy -= pi;
    const Double4 m = at(f.mass);
    ax += m * (txx * gxq + txy * gyq);
    ay += m * (txy * gxq + tyy * gyq);
  }
  ax_out = lane_sum(ax);
  ay_out = lane_sum(ay);
}

// The candidates of a point (xi, yi) within the kernel support, in index order, with W
// and ∇W (kernel_terms) into index/gx/gy/w, which have room for all `count` candidates;
// returns how many are within the support.
GRAINFLOW_SIMD_CLONES
std::size_t gather_neighbours(const Kernel& kernel, double xi, double yi, const std::uint32_t* cand,
                              std::uint32_t count, const double* px, const double* py,
                              std::uint32_t* index, double* gx, double* gy, double* w) {
  const double r_cut2 = kernel.support() * kernel.support();
  // Every candidate is written and the count advanced only for those within the
  // support: no branch on a distance test that fails for a third of them.
  std::size_t c = 0;
  for (std::uint32_t q = 0; q < count; ++q) {
    const std::uint32_t j = cand[q];
    const double dx = xi - px[j], dy = yi - py[j];
    index[c] = j;
    gx[c] = dx;
    gy[c] = dy;
    w[c] = dx * dx + dy * dy;
    c += w[c] < r_cut2 ? 1 : 0;
  }
  kernel_terms(kernel, c, w, gx, gy);
  return c;
}

// Artificial stress of one particle (Gray, Monaghan & Swift 2001, eq. 4.6–4.8): in the
// principal frame R' = −ε σ'/ρ² on each tensile principal stress, zero otherwise.
void artificial_stress(double eps, double sxx, double syy, double sxy, double rho, double& rxx,
                       double& ryy, double& rxy) {
  const double centre = 0.5 * (sxx + syy), half_diff = 0.5 * (sxx - syy);
  if (centre + std::sqrt(half_diff * half_diff + sxy * sxy) <= 0.0) {  // no tension
    rxx = ryy = rxy = 0.0;
    return;
  }
  const double theta = 0.5 * std::atan2(2.0 * sxy, sxx - syy);
  const double c = std::cos(theta), s = std::sin(theta);
  const double s1 = c * c * sxx + 2.0 * s * c * sxy + s * s * syy;
  const double s2 = s * s * sxx - 2.0 * s * c * sxy + c * c * syy;
  const double inv_rho2 = 1.0 / (rho * rho);
  const double r1 = s1 > 0.0 ? -eps * s1 * inv_rho2 : 0.0;
  const double r2 = s2 > 0.0 ? -eps * s2 * inv_rho2 : 0.0;
  rxx = r1 * c * c + r2 * s * s;
  ryy = r1 * s * s + r2 * c * c;
  rxy = (r1 - r2) * s * c;
}

// Calls f(j, dx, dy, W) for the candidates j of a point (px, py) that lie within the
// kernel support, in the candidates' (index) order; (dx, dy) = (px, py) − x_j.
template <class F>
void for_each_within_support(const Kernel& kernel, const std::uint32_t* candidates,
                             std::uint32_t count, double px, double py, const double* x,
                             const double* y, F&& f) {
  const double r_cut2 = kernel.support() * kernel.support();
  for (std::uint32_t q = 0; q < count; ++q) {
    const std::uint32_t j = candidates[q];
    const double dx = px - x[j], dy = py - y[j];
    const double r2 = dx * dx + dy * dy;
    if (r2 < r_cut2)
      f(j, dx, dy, kernel_value(kernel, std::sqrt(r2)));
  }
}

}  // namespace

Solver::Solver(SolverSetup setup, Particles particles, double time, std::int64_t step,
               double discharged_mass, bool accelerations_valid,
               const std::vector<double>* gas_state)
    : SolverCore<2>(std::move(setup), std::move(particles), time, step, discharged_mass) {
  const SolverParams& sp = setup_.params;
  if (axisymmetric() && (setup_.gas.enabled || setup_.side_faces.depth > 0.0))
    throw std::invalid_argument(
        "the gas phase and the side faces' friction are not available in axisymmetry");
  const int layers = static_cast<int>(std::ceil(kernel_.support() / sp.spacing));
  wall_reach_ = kernel_.support() + layers * sp.spacing;
  for (std::size_t w = 0; w < setup_.walls.size(); ++w)
    if (!setup_.walls[w].acts_beyond_ends) {
      if (w >= 64)  // one bit per wall in beyond_wall_end_
        throw std::invalid_argument("wall '" + setup_.walls[w].name +
                                    "': only the first 64 walls may end on another surface");
      walls_cut_at_ends_.push_back(w);
    }
  std::vector<WallPoint> points;
  for (std::size_t w = 0; w < setup_.walls.size(); ++w) {
    auto pts = make_wall_points(setup_.walls[w], static_cast<int>(w), sp.spacing, layers);
    points.insert(points.end(), pts.begin(), pts.end());
  }
  walls_.assign(std::move(points), setup_.materials.empty() ? 1.0 : setup_.materials[0].density);
  walls_.compute_coverage(setup_.walls, kernel_, sp.spacing, layers);
  if (setup_.gas.enabled) {
    gas_ = std::make_unique<GasPhase>(setup_.gas, setup_.materials);
    if (accelerations_valid && gas_state) {
      gas_->restore(*gas_state);
      gas_solved_ = true;
    }
  }
  place_walls();
  // A restart keeps the stored order (sorting would change the order of every sum);
  // the lists are built either way, since the first step's wall safeguard reads them.
  if (!accelerations_valid)
    sort_particles();
  build_candidate_lists();
  build_neighbour_lists();
  // A restart computes these too, for wall_loads() before its first step; the step
  // computes them anew before it reads them, so they change no bit of its result.
  rxx_.assign(p_.size(), 0.0);
  ryy_.assign(p_.size(), 0.0);
  rxy_.assign(p_.size(), 0.0);
  const double eps = sp.artificial_stress;
  for (std::size_t i = 0; i < p_.size(); ++i)
    if (eps > 0.0)
      artificial_stress(eps, p_.sxx[i], p_.syy[i], p_.sxy[i], p_.density[i], rxx_[i], ryy_[i],
                        rxy_[i]);
  extrapolate_wall_velocity();
  extrapolate_wall_stress();
  if (!accelerations_valid)
    compute_accelerations(sp.fixed_dt > 0.0 ? sp.fixed_dt : stable_dt());
  else
    prepare_pair_fields();
}

// A gate that has opened leaves the candidate lists, which are rebuilt without it.
void Solver::place_walls() {
  if (walls_.place(setup_.walls, time_))
    candidates_origin_.invalidate();
}

// A safeguard, not the wall model: a particle of the bulk found behind a wall (a fast
// impact can carry it through the dummy layers within one step) is put back on the
// surface with its velocity into the wall removed. For a free grain (solver.h) this is
// the wall model: its contact as a rigid grain of diameter Δx.
void Solver::enforce_walls() {
  const auto n = static_cast<std::ptrdiff_t>(p_.size());
  const double band = kernel_.support();
  const double gap = 0.25 * setup_.params.spacing, radius = 0.5 * setup_.params.spacing;
  std::int64_t corrections = 0;
#pragma omp parallel for schedule(static) reduction(+ : corrections)
  for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    // Within one step (|v| Δt ≤ C h) only a particle that had wall points within the
    // support can have crossed a wall surface, whose dummy layers are a support deep.
    if (wall_nb_.count[i] == 0 && beyond_wall_end_[i] == 0)
      continue;
    const bool free_grain = !in_bulk(i);
    for (std::size_t w = 0; w < setup_.walls.size(); ++w) {
      if (!walls_.present[w])
        continue;
      const Wall& wall = setup_.walls[w];
      const Eigen::Vector2d local = Eigen::Vector2d(p_.x[i], p_.y[i]) - walls_.wall_d[w];
      const PolylineProximity pr = polyline_proximity(wall.points, local);
      if (free_grain && pr.covered && pr.material_side && pr.distance < radius) {
        free_grain_contact(i, w, pr, radius);
        continue;
      }
      if (!pr.covered || pr.material_side || pr.distance > band)
        continue;
      if (free_grain) {
        free_grain_contact(i, w, pr, radius);
        continue;
      }
      const Eigen::Vector2d fixed = pr.closest + gap * pr.normal + walls_.wall_d[w];
      p_.x[i] = fixed.x();
      p_.y[i] = fixed.y();
      const Eigen::Vector2d rel = Eigen::Vector2d(p_.vx[i], p_.vy[i]) - walls_.wall_v[w];
      const double vn = rel.dot(pr.normal);
      if (vn < 0.0) {
        p_.vx[i] -= vn * pr.normal.x();
        p_.vy[i] -= vn * pr.normal.y();
      }
      ++corrections;
    }
  }
  wall_corrections_ += corrections;
}

// A free grain within `radius` (Δx/2) of wall w (or behind it): put at that distance from
// the surface, its velocity into the wall removed, its slip reduced by μ times the
// removed part.
void Solver::free_grain_contact(std::size_t i, std::size_t w, const PolylineProximity& pr,
                                double radius) {
  const Eigen::Vector2d fixed = pr.closest + radius * pr.normal + walls_.wall_d[w];
  p_.x[i] = fixed.x();
  p_.y[i] = fixed.y();
  const Eigen::Vector2d rel = Eigen::Vector2d(p_.vx[i], p_.vy[i]) - walls_.wall_v[w];
  const double vn = rel.dot(pr.normal);
  if (vn >= 0.0)
    return;  // leaving the wall
  const Eigen::Vector2d slip = rel - vn * pr.normal;
  const double speed = slip.norm();
  const double cut = std::min(setup_.walls[w].friction * -vn, speed);
  Eigen::Vector2d change = -vn * pr.normal;
  if (speed > 0.0)
    change -= cut / speed * slip;
  p_.vx[i] += change.x();
  p_.vy[i] += change.y();
}

void Solver::build_candidate_lists() {
  const SolverParams& sp = setup_.params;
  const double reach = kernel_.support() + std::max(sp.neighbour_skin, 0.0) * sp.spacing;
  const std::size_t n = p_.size(), nw = walls_.x[0].size();
  const double* x = p_.x.data();
  const double* y = p_.y.data();
  cells_.build(x, y, n, reach);
  wall_cells_.build(walls_.x[0].data(), walls_.x[1].data(), nw, reach);
  // The points of walls that are gone (opened gates) are nobody's candidates.
  std::vector<std::uint8_t> present(nw);
  for (std::size_t k = 0; k < nw; ++k)
    present[k] = walls_.present[static_cast<std::size_t>(walls_.points[k].wall)];
  candidates_.build(cells_, reach, n, x, y, x, y, true);
  wall_candidates_.build(wall_cells_, reach, n, x, y, walls_.x[0].data(), walls_.x[1].data(), false,
                         present.data());
  wall_point_candidates_.build(cells_, reach, nw, walls_.x[0].data(), walls_.x[1].data(), x, y);
  nb_.lay_out(candidates_, n);
  wall_nb_.lay_out(wall_candidates_, n);
  candidates_origin_.record(p_, walls_.wall_d);
}

void Solver::step() {
  ring_.gradient_fresh = false;  // the particles move
  const double dt = begin_step();
  place_walls();
  enforce_walls();
  discharge_outlets();
  check_domain();
  if (resort_due())
    sort_particles();
  if (candidates_stale())
    build_candidate_lists();
  build_neighbour_lists();
  extrapolate_wall_velocity();
  update_rates_and_stress(dt);
  extrapolate_wall_stress();
  compute_accelerations(dt);
  end_step(dt);
}

void Solver::NeighbourList::lay_out(const CandidateRows& candidates, std::size_t n) {
  offset.resize(n + 1);
  offset[0] = 0;
  for (std::size_t i = 0; i < n; ++i)
    offset[i + 1] = offset[i] + padded(candidates.size(i));
  count.resize(n);
  index.resize(offset[n]);
  gx.resize(offset[n]);
  gy.resize(offset[n]);
  w.resize(offset[n]);
}

double Solver::mean_neighbours() const {
  return steps::mean_count(nb_.count);
}

std::size_t Solver::bytes_per_particle() const {
  const std::size_t n = std::max<std::size_t>(p_.size(), 1);
  const std::size_t list = sizeof(std::uint32_t) + 3 * sizeof(double);
  const std::size_t entries = nb_.index.size() + wall_nb_.index.size();
  const std::size_t verlet =
      (candidates_.index.size() + wall_candidates_.index.size()) * sizeof(std::uint32_t) / n +
      2 * sizeof(std::size_t) + 2 * sizeof(double);
  // Work arrays: R, σ/ρ², m/ρ and the sound speed per particle, and the wall-end bits.
  return p_.bytes_per_particle() + 8 * sizeof(double) + sizeof(std::uint64_t) +
         2 * sizeof(std::uint32_t) + entries * list / n +
         2 * (sizeof(std::uint32_t) + sizeof(std::size_t)) + verlet;
}

// One pass over the candidate lists per step; both pair loops then read the stored
// kernel values. The rows were laid out for the candidates when these were built.
void Solver::build_neighbour_lists() {
  const auto n = static_cast<std::ptrdiff_t>(p_.size());
  beyond_wall_end_.resize(p_.size());
  const double* x = p_.x.data();
  const double* y = p_.y.data();
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    const std::size_t base = nb_.offset[i], wbase = wall_nb_.offset[i];
    const std::size_t c = gather_neighbours(
        kernel_, x[i], y[i], candidates_.row(i), candidates_.size(i), x, y, nb_.index.data() + base,
        nb_.gx.data() + base, nb_.gy.data() + base, nb_.w.data() + base);
    nb_.count[i] = static_cast<std::uint32_t>(c);
    // Null entries up to whole lanes (each row is a multiple of the lanes).
    for (std::size_t q = base + c; q < base + padded(c); ++q) {
      nb_.index[q] = static_cast<std::uint32_t>(i);
      nb_.gx[q] = nb_.gy[q] = nb_.w[q] = 0.0;
    }
    std::size_t cw = gather_neighbours(
        kernel_, x[i], y[i], wall_candidates_.row(i), wall_candidates_.size(i), walls_.x[0].data(),
        walls_.x[1].data(), wall_nb_.index.data() + wbase, wall_nb_.gx.data() + wbase,
        wall_nb_.gy.data() + wbase, wall_nb_.w.data() + wbase);
    const std::uint64_t ends = cw > 0 ? walls_ended_at(x[i], y[i]) : 0;
    if (ends != 0)
      cw = drop_ended_walls(ends, wbase, cw);
    beyond_wall_end_[i] = ends;
    wall_nb_.count[i] = static_cast<std::uint32_t>(cw);
  }
}

// A wall that does not act beyond its ends (Wall::acts_beyond_ends) acts only on material
// it covers: beyond either end of its polyline (where the nearest point of the wall is
// an end) a particle does not see the wall's dummy particles, nor do they see it. The
// fill shoe's walls end on the plate, and material in the die below a passing wall's
// end lies beyond that end, yet within a kernel support of its lowest dummy layers;
// seeing them, the die's top layer was dragged along with the wall and pinched against
// the die's far edge (docs/sph.md, "Walls and outlets"). Bit w of the result is set when
// the point is beyond an end of such a wall w.
std::uint64_t Solver::walls_ended_at(double x, double y) const {
  std::uint64_t ends = 0;
  for (const std::size_t w : walls_cut_at_ends_) {
    const std::vector<Eigen::Vector2d>& pts = setup_.walls[w].points;
    const Eigen::Vector2d local = Eigen::Vector2d(x, y) - walls_.wall_d[w];
    // Every dummy particle lies within wall_reach_ − support of the polyline, so a point
    // farther than wall_reach_ from both ends sees none of this wall's dummies through an
    // end.
    const double r2 = wall_reach_ * wall_reach_;
    if ((local - pts.front()).squaredNorm() >= r2 && (local - pts.back()).squaredNorm() >= r2)
      continue;
    if (!polyline_proximity(pts, local).covered)
      ends |= wall_end_bit(static_cast<int>(w));
  }
  return ends;
}

// Removes from the wall-neighbour entries [base, base + count) those of the walls in
// `ends`, keeping the order of the rest; returns the new count.
std::size_t Solver::drop_ended_walls(std::uint64_t ends, std::size_t base, std::size_t count) {
  std::size_t kept = base;
  for (std::size_t q = base; q < base + count; ++q) {
    if (ends & wall_end_bit(walls_.points[wall_nb_.index[q]].wall))
      continue;
    wall_nb_.index[kept] = wall_nb_.index[q];
    wall_nb_.gx[kept] = wall_nb_.gx[q];
    wall_nb_.gy[kept] = wall_nb_.gy[q];
    wall_nb_.w[kept] = wall_nb_.w[q];
    ++kept;
  }
  return kept - base;
}

// A free grain (solver.h; steps::release_free_grain) with no artificial stress and no
// density rate.
void Solver::release_free_grain(std::size_t i) {
  rxx_[i] = ryy_[i] = rxy_[i] = 0.0;
  p_.ax[i] = 0.0;  // the density rate (update_rates_and_stress)
  steps::release_free_grain<2>(setup_.materials[static_cast<std::size_t>(p_.material[i])], p_, i);
}

void Solver::update_rates_and_stress(double dt) {
  const SolverParams& sp = setup_.params;
  const auto n = static_cast<std::ptrdiff_t>(p_.size());
  const double wall_volume = sp.spacing * sp.spacing;
  rxx_.resize(p_.size());
  ryy_.resize(p_.size());
  rxy_.resize(p_.size());
  const double* vx = p_.vx.data();
  const double* vy = p_.vy.data();
  const double* rho = p_.density.data();
  // Vⱼ = mⱼ/ρⱼ once per particle rather than once per pair (axisymmetry: ring_gradient
  // weighs with m* instead).
  const bool hoop = axisymmetric();
  if (hoop) {
    ring_.grad_rx.resize(p_.size());
    ring_.grad_rz.resize(p_.size());
  } else {
    volume_.resize(p_.size());
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
      const auto i = static_cast<std::size_t>(ii);
      volume_[i] = p_.mass[i] / rho[i];
    }
  }
  const double* vol = volume_.data();
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    if (!in_bulk(i)) {
      release_free_grain(i);
      continue;
    }
    const double vxi = vx[i], vyi = vy[i];
    const std::size_t base = nb_.offset[i];
    double sums[4];
    const double rho_i = rho[i];
    if (hoop) {
      ring_gradient(i, vx, vy, walls_.v[0].data(), walls_.v[1].data(), sums);
    } else {
      material_velocity_gradient(vx, vy, vol, i, nb_.index.data() + base, nb_.gx.data() + base,
                                 nb_.gy.data() + base, padded(nb_.count[i]), sums);
      const std::size_t wbase = wall_nb_.offset[i], wend = wbase + wall_nb_.count[i];
      for (std::size_t c = wbase; c < wend; ++c) {
        const std::uint32_t k = wall_nb_.index[c];
        const double gx = wall_nb_.gx[c], gy = wall_nb_.gy[c];
        const double dvx = walls_.v[0][k] - vxi, dvy = walls_.v[1][k] - vyi;
        sums[0] += wall_volume * dvx * gx;
        sums[1] += wall_volume * dvx * gy;
        sums[2] += wall_volume * dvy * gx;
        sums[3] += wall_volume * dvy * gy;
      }
    }
    const double l00 = sums[0], l01 = sums[1], l10 = sums[2], l11 = sums[3];
    VelocityGradient l;
    l << l00, l01, l10, l11;
    Deformation d = deformation(l);
    if (hoop) {
      // ε̇_θθ = v·∇r / r with the ∇r of the momentum's hoop term: their works match.
      double dr[4];
      ring_gradient(i, p_.x.data(), p_.x.data(), walls_.x[0].data(), walls_.x[0].data(), dr);
      d.dzz = (vxi * dr[0] + vyi * dr[1]) / hoop_radius(i);
      ring_.grad_rx[i] = dr[0];
      ring_.grad_rz[i] = dr[1];
    }
    const auto mat = static_cast<std::size_t>(p_.material[i]);
    const Material& material = setup_.materials[mat];
    Stress s = steps::stress_of<2>(p_, i);
    MaterialState state = steps::material_state(p_, i);
    update_stress(material, dp_[mat], d, dt, state, s);
    steps::store_state<2>(p_, i, state, s);
    // Continuity as dρᵢ/dt = −ρᵢ tr Lᵢ, from the same velocity gradient (material and wall
    // particles) that drives the stress, so density and stress see one volumetric strain
    // rate. The mass-weighted sum −Σⱼ mⱼ vᵢⱼ·∇Wᵢⱼ next to a wall term weighted by ρᵢ let
    // a particle on a wall whose neighbours are looser than itself gain density while its
    // stress stayed at the tension cut-off (ρ 1540 → 5300 kg/m³ on the die plate, which
    // then gave way when the shoe stopped). Neighbours read ρ in this loop, so the rate
    // waits in ax (recomputed below) and the density is advanced after the loop.
    p_.ax[i] = -rho_i * (l00 + l11 + d.dzz);
    if (sp.artificial_stress > 0.0)
      artificial_stress(sp.artificial_stress, s.xx, s.yy, s.xy, rho_i, rxx_[i], ryy_[i], rxy_[i]);
    else
      rxx_[i] = ryy_[i] = rxy_[i] = 0.0;
  }
  steps::advance_density(p_, p_.ax.data(), dt, min_density_);
  ring_.gradient_fresh = hoop;
}

// Wall velocity (Adami, Hu & Adams 2012, eq. 22–23): the Shepard average ṽ of the
// neighbouring material's velocity; its tangential part is kept (free slip) and its
// normal part mirrored about the wall's own, 2 v_wall·n − ṽ·n (no penetration). In a
// corner region, reflected about both walls, the whole vector is mirrored.
void Solver::extrapolate_wall_velocity() {
  const auto nw = static_cast<std::ptrdiff_t>(walls_.points.size());
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t kk = 0; kk < nw; ++kk) {
    const auto k = static_cast<std::size_t>(kk);
    const double xk = walls_.x[0][k], yk = walls_.x[1][k];
    const WallPoint& wp = walls_.points[k];
    const std::uint64_t bit = wall_end_bit(wp.wall);
    double sw = 0.0, svx = 0.0, svy = 0.0;
    for_each_within_support(kernel_, wall_point_candidates_.row(k), wall_point_candidates_.size(k),
                            xk, yk, p_.x.data(), p_.y.data(),
                            [&](std::uint32_t j, double, double, double w) {
                              if ((beyond_wall_end_[j] & bit) || !in_bulk(j))
                                return;
                              sw += w;
                              svx += p_.vx[j] * w;
                              svy += p_.vy[j] * w;
                            });
    const Eigen::Vector2d& vw = walls_.wall_v[static_cast<std::size_t>(wp.wall)];
    const double ex = sw > 0.0 ? svx / sw : vw.x(), ey = sw > 0.0 ? svy / sw : vw.y();
    if (wp.corner) {
      walls_.v[0][k] = 2.0 * vw.x() - ex;
      walls_.v[1][k] = 2.0 * vw.y() - ey;
      continue;
    }
    const double vn = 2.0 * (vw.x() * wp.nx + vw.y() * wp.ny) - (ex * wp.nx + ey * wp.ny);
    const double en = ex * wp.nx + ey * wp.ny;
    walls_.v[0][k] = ex + (vn - en) * wp.nx;
    walls_.v[1][k] = ey + (vn - en) * wp.ny;
  }
}

// Wall stress (after Adami, Hu & Adams 2012, eq. 27): the Shepard average σ̄ of the
// neighbouring material's stress plus the hydrostatic increment to the wall particle.
// Equilibrium across the wall, ∂σ_nn/∂n = −ρ b_n with b = g − a_w, gives the normal
// stress the increment (b·n) Σ ρ_f (r_wf·n) W / Σ W, applied to σ_nn alone (exact for a
// layered geostatic state on a floor; nothing on a wall parallel to b). In a corner
// region, where n is not defined, the increment (b·Σ ρ_f r_wf W / Σ W) is applied to the
// normal stress along b. (Applied along b everywhere, as before, it gave the dummies of
// an inclined floor a shear ρ b_n d tan θ that the mirroring turned into a push
// downhill: a block on a 30° incline with μ = 0.3 slid at 2.55 m/s², 8 % faster than
// Coulomb's law, against 2.30 now.) The shear in the wall's frame is mirrored (free
// slip); in a corner region the point reflection leaves the tensor as it is. The wall
// pulls no material: a tensile normal stress is cut to zero.
void Solver::extrapolate_wall_stress() {
  const auto nw = static_cast<std::ptrdiff_t>(walls_.points.size());
  const double gx = setup_.params.gravity_x, gy = setup_.params.gravity_y;
  const double rho0 = setup_.materials.empty() ? 1.0 : setup_.materials[0].density;
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t kk = 0; kk < nw; ++kk) {
    const auto k = static_cast<std::size_t>(kk);
    const double xk = walls_.x[0][k], yk = walls_.x[1][k];
    const WallPoint& wp = walls_.points[k];
    const std::uint64_t bit = wall_end_bit(wp.wall);
    double sw = 0.0, sxx = 0.0, syy = 0.0, sxy = 0.0, srho = 0.0, hx = 0.0, hy = 0.0;
    double s_rel = 0.0;  // Σ (ρ/ρ₀) W: the number density the covering material has
    for_each_within_support(
        kernel_, wall_point_candidates_.row(k), wall_point_candidates_.size(k), xk, yk, p_.x.data(),
        p_.y.data(), [&](std::uint32_t j, double dx, double dy, double w) {
          if ((beyond_wall_end_[j] & bit) || !in_bulk(j))
            return;
          sw += w;
          sxx += p_.sxx[j] * w;
          syy += p_.syy[j] * w;
          sxy += p_.sxy[j] * w;
          srho += p_.density[j] * w;
          s_rel += p_.density[j] * inv_rest_density_[static_cast<std::size_t>(p_.material[j])] * w;
          hx += p_.density[j] * dx * w;
          hy += p_.density[j] * dy * w;
        });
    if (sw <= 0.0) {
      walls_.s[0][k] = walls_.s[1][k] = walls_.s[2][k] = 0.0;
      walls_.rho[k] = rho0;
      continue;
    }
    const Eigen::Vector2d& aw = walls_.wall_a[static_cast<std::size_t>(wp.wall)];
    sxx /= sw;
    syy /= sw;
    sxy /= sw;
    const double bx = gx - aw.x(), by = gy - aw.y();
    const double b = std::sqrt(bx * bx + by * by);
    if (wp.corner && b > 0.0) {
      const double hydro = (bx * hx + by * hy) / sw;
      const double ux = bx / b, uy = by / b;
      sxx -= hydro * ux * ux;
      syy -= hydro * uy * uy;
      sxy -= hydro * ux * uy;
    } else if (!wp.corner) {
      const double hydro = (bx * wp.nx + by * wp.ny) * (hx * wp.nx + hy * wp.ny) / sw;
      sxx -= hydro * wp.nx * wp.nx;
      syy -= hydro * wp.ny * wp.ny;
      sxy -= hydro * wp.nx * wp.ny;
    }
    if (!wp.corner) {
      const double nx = wp.nx, ny = wp.ny, tx = -ny, ty = nx;
      const double s_nn = nx * nx * sxx + 2.0 * nx * ny * sxy + ny * ny * syy;
      const double s_tt = tx * tx * sxx + 2.0 * tx * ty * sxy + ty * ty * syy;
      const double m_tn = -(tx * nx * sxx + (tx * ny + ty * nx) * sxy + ty * ny * syy);
      sxx = s_tt * tx * tx + s_nn * nx * nx + 2.0 * m_tn * tx * nx;
      syy = s_tt * ty * ty + s_nn * ny * ny + 2.0 * m_tn * ty * ny;
      sxy = s_tt * tx * ty + s_nn * nx * ny + m_tn * (tx * ny + ty * nx);
    }
    const double s_nn = wp.nx * wp.nx * sxx + 2.0 * wp.nx * wp.ny * sxy + wp.ny * wp.ny * syy;
    if (s_nn > 0.0) {
      sxx -= s_nn * wp.nx * wp.nx;
      syy -= s_nn * wp.ny * wp.ny;
      sxy -= s_nn * wp.nx * wp.ny;
    }
    if (!wp.corner) {
      // The normal stress along the wall fades where the material does not cover the
      // dummy's support (WallStage::compute_coverage): the free surface beyond an edge.
      const double c = walls_.coverage(k, sw, s_rel);
      const double tx = -wp.ny, ty = wp.nx;
      const double s_tt = tx * tx * sxx + 2.0 * tx * ty * sxy + ty * ty * syy;
      const double d = (c - 1.0) * s_tt;
      sxx += d * tx * tx;
      syy += d * ty * ty;
      sxy += d * tx * ty;
    }
    walls_.s[0][k] = sxx;
    walls_.s[1][k] = syy;
    walls_.s[2][k] = sxy;
    walls_.rho[k] = srho / sw;
  }
}

template <class OnPair>
Solver::WallTerm Solver::wall_term(std::size_t i, double dt, OnPair&& on_pair) const {
  const SolverParams& sp = setup_.params;
  const double h = kernel_.h, eta2 = 0.01 * h * h;
  const double alpha = sp.viscosity_alpha, beta = sp.viscosity_beta;
  const pair_terms::Viscosity viscosity{h, eta2, alpha, beta};
  const bool use_r = sp.artificial_stress > 0.0;
  const double inv_wdx = 1.0 / w_dx_;
  const double wall_volume = sp.spacing * sp.spacing;
  const double xi = p_.x[i], yi = p_.y[i], vxi = p_.vx[i], vyi = p_.vy[i];
  const double axx_i = txx_[i], ayy_i = tyy_[i], axy_i = txy_[i];
  const bool ring = axisymmetric();
  const double rxx_i = rxx_[i], ryy_i = ryy_[i], rxy_i = rxy_[i];
  const double ci = particle_sound_speed_[i], rho_i = p_.density[i];
  WallTerm t;
  double nwx = 0.0, nwy = 0.0, mu_w = 0.0, vwx = 0.0, vwy = 0.0, sw = 0.0;
  const std::size_t wbase = wall_nb_.offset[i], wend = wbase + wall_nb_.count[i];
  for (std::size_t q = wbase; q < wend; ++q) {
    const std::uint32_t k = wall_nb_.index[q];
    const double gx = wall_nb_.gx[q], gy = wall_nb_.gy[q], w = wall_nb_.w[q];
    const double dx = xi - walls_.x[0][k], dy = yi - walls_.x[1][k];
    const WallPoint& wp = walls_.points[k];
    const auto wall = static_cast<std::size_t>(wp.wall);
    const double rho_w = walls_.rho[k];
    const double m_w = rho_w * wall_volume;
    const double inv_r2w = 1.0 / (rho_w * rho_w);
    // In axisymmetry the dummy's starred mass is m_w r_w, r_w its signed x (the starred
    // fields are odd about the axis), and its own m* σ*/ρ*² is m_w σ_w/ρ_w², the planar
    // term; viscosity and artificial stress stay planar.
    const double r_w = ring ? walls_.x[0][k] : 1.0;
    double txx = axx_i * r_w + walls_.s[0][k] * inv_r2w;
    double tyy = ayy_i * r_w + walls_.s[1][k] * inv_r2w;
    double txy = axy_i * r_w + walls_.s[2][k] * inv_r2w;
    if (use_r) {
      const double f4 = pair_terms::tensile_factor(w, inv_wdx);
      txx += rxx_i * f4;
      tyy += ryy_i * f4;
      txy += rxy_i * f4;
    }
    const Eigen::Vector2d& vw = walls_.wall_v[wall];
    const double pi_iw = pair_terms::artificial_viscosity(
        viscosity, (vxi - walls_.v[0][k]) * dx + (vyi - walls_.v[1][k]) * dy, dx * dx + dy * dy,
        -alpha * ci, rho_i + rho_w);
    txx -= pi_iw;
    tyy -= pi_iw;
    const double ax = m_w * (txx * gx + txy * gy), ay = m_w * (txy * gx + tyy * gy);
    on_pair(k, ax, ay);
    t.ax += ax;
    t.ay += ay;
    nwx += wp.nx * w;
    nwy += wp.ny * w;
    mu_w += setup_.walls[wall].friction * w;
    vwx += vw.x() * w;
    vwy += vw.y() * w;
    sw += w;
  }
  t.weight = sw;
  const Eigen::Vector2d friction =
      steps::coulomb_friction<2>({t.ax, t.ay}, {nwx, nwy}, mu_w, {vxi, vyi}, {vwx, vwy}, sw, dt);
  t.friction_x = friction.x();
  t.friction_y = friction.y();
  return t;
}

Solver::WallLoads Solver::wall_loads() const {
  WallLoads loads;
  loads.force.assign(setup_.walls.size(), Eigen::Vector2d::Zero());
  const double dt = forces_dt();
  steps::book_wall_loads<2>(
      p_.size(), p_.mass, wall_nb_, walls_.points, [&](std::size_t i) { return in_bulk(i); },
      [&](std::size_t i, const auto& on_pair) {
        const WallTerm t = wall_term(
            i, dt, [&](std::uint32_t k, double ax, double ay) { on_pair(k, {ax, ay}); });
        return Eigen::Vector2d(t.friction_x, t.friction_y);
      },
      loads.force, loads.base);
  return loads;
}

void Solver::ring_gradient(std::size_t i, const double* fx, const double* fy, const double* wfx,
                           const double* wfy, double g[4]) const {
  // The material sum with the ring masses M = 2π m*, scaled once.
  const std::size_t base = nb_.offset[i];
  material_velocity_gradient(fx, fy, p_.mass.data(), i, nb_.index.data() + base,
                             nb_.gx.data() + base, nb_.gy.data() + base, padded(nb_.count[i]), g);
  const double inv_2pi = 0.5 / std::numbers::pi;
  for (int c = 0; c < 4; ++c)
    g[c] *= inv_2pi;
  const double wall_area = setup_.params.spacing * setup_.params.spacing;
  const std::size_t wbase = wall_nb_.offset[i], wend = wbase + wall_nb_.count[i];
  for (std::size_t q = wbase; q < wend; ++q) {
    const std::uint32_t k = wall_nb_.index[q];
    const double m_w = walls_.rho[k] * walls_.x[0][k] * wall_area;  // signed: odd about the axis
    const double dfx = wfx[k] - fx[i], dfy = wfy[k] - fy[i];
    g[0] += m_w * dfx * wall_nb_.gx[q];
    g[1] += m_w * dfx * wall_nb_.gy[q];
    g[2] += m_w * dfy * wall_nb_.gx[q];
    g[3] += m_w * dfy * wall_nb_.gy[q];
  }
  const double inv_rho_star = 1.0 / (p_.density[i] * hoop_radius(i));
  for (int c = 0; c < 4; ++c)
    g[c] *= inv_rho_star;
}

// σ/ρ² and the sound speed once per particle rather than once per pair. In axisymmetry
// the starred fields of the pair sums (solver.h): σ/(ρ² r), m* = M/(2π), ρ* = ρ r, R/r.
void Solver::prepare_pair_fields() {
  const auto n = static_cast<std::ptrdiff_t>(p_.size());
  txx_.resize(p_.size());
  tyy_.resize(p_.size());
  txy_.resize(p_.size());
  particle_sound_speed_.resize(p_.size());
  const bool ring = axisymmetric();
  if (ring) {
    for (std::vector<double>* f : {&ring_.rho, &ring_.rxx, &ring_.ryy, &ring_.rxy})
      f->resize(p_.size());
  }
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    double inv_r2 = 1.0 / (p_.density[i] * p_.density[i]);
    if (ring) {
      const double r = hoop_radius(i);
      inv_r2 /= r;
      ring_.rho[i] = p_.density[i] * r;
      ring_.rxx[i] = rxx_[i] / r;
      ring_.ryy[i] = ryy_[i] / r;
      ring_.rxy[i] = rxy_[i] / r;
    }
    txx_[i] = p_.sxx[i] * inv_r2;
    tyy_[i] = p_.syy[i] * inv_r2;
    txy_[i] = p_.sxy[i] * inv_r2;
    particle_sound_speed_[i] = sound_speed_[static_cast<std::size_t>(p_.material[i])];
  }
}

void Solver::compute_accelerations(double dt) {
  const SolverParams& sp = setup_.params;
  const auto n = static_cast<std::ptrdiff_t>(p_.size());
  const double h = kernel_.h, eta2 = 0.01 * h * h;
  const double alpha = sp.viscosity_alpha, beta = sp.viscosity_beta;
  const double inv_wdx = 1.0 / w_dx_;
  force_dt_ = dt;
  const double* x = p_.x.data();
  const double* y = p_.y.data();
  const double* vx = p_.vx.data();
  const double* vy = p_.vy.data();
  const double* rho = p_.density.data();
  const std::int32_t* mat = p_.material.data();
  const bool ring = axisymmetric();
  prepare_pair_fields();
  const double* mass = p_.mass.data();  // ring masses M = 2π m* in axisymmetry: scaled below
  const double inv_2pi = 0.5 / std::numbers::pi;
  const double* pair_rho = ring ? ring_.rho.data() : rho;
  const double* pair_rxx = ring ? ring_.rxx.data() : rxx_.data();
  const double* pair_ryy = ring ? ring_.ryy.data() : ryy_.data();
  const double* pair_rxy = ring ? ring_.rxy.data() : rxy_.data();
  if (gas_ && (!gas_solved_ || step_ % std::max(setup_.gas.every, 1) == 0)) {
    gas_->solve(p_, setup_.walls, walls_.wall_d, walls_.wall_v);
    gas_solved_ = true;
  }
  const SideFaces& faces = setup_.side_faces;
  const double side_decel = faces.depth > 0.0 ? 2.0 * faces.friction / faces.depth : 0.0;
  const int moving = faces.moving_wall;
  double face_box[4] = {0.0, 0.0, 0.0, 0.0};  // x_min, x_max, y_min, y_max of its faces
  if (moving >= 0) {
    const auto w = static_cast<std::size_t>(moving);
    face_box[0] = face_box[2] = std::numeric_limits<double>::infinity();
    face_box[1] = face_box[3] = -std::numeric_limits<double>::infinity();
    for (const Eigen::Vector2d& q : setup_.walls[w].points) {
      face_box[0] = std::min(face_box[0], q.x() + walls_.wall_d[w].x());
      face_box[1] = std::max(face_box[1], q.x() + walls_.wall_d[w].x());
      face_box[2] = std::min(face_box[2], q.y() + walls_.wall_d[w].y());
      face_box[3] = std::max(face_box[3], q.y() + walls_.wall_d[w].y());
    }
  }
  const GasPhase* gas = gas_.get();
  const double* cs = particle_sound_speed_.data();
  const double* sr_xx = txx_.data();
  const double* sr_yy = tyy_.data();
  const double* sr_xy = txy_.data();
  const MomentumFields fields{
      x,      y,     vx,    vy,       mass,     pair_rho, cs,
      sr_xx,  sr_yy, sr_xy, pair_rxx, pair_ryy, pair_rxy, {h, eta2, alpha, beta},
      inv_wdx};
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    const double xi = x[i], yi = y[i], vxi = vx[i], vyi = vy[i];
    const double rho_i = rho[i];
    const std::size_t base = nb_.offset[i];
    double ax = 0.0, ay = 0.0;
    material_momentum(fields, i, nb_.index.data() + base, nb_.gx.data() + base,
                      nb_.gy.data() + base, nb_.w.data() + base, padded(nb_.count[i]), ax, ay);
    if (ring) {
      ax *= inv_2pi;
      ay *= inv_2pi;
    }
    double awx = 0.0, awy = 0.0;
    if (in_bulk(i)) {
      const WallTerm wt = wall_term(i, dt, [](std::uint32_t, double, double) {});
      awx = wt.ax + wt.friction_x;
      awy = wt.ay + wt.friction_y;
      if (ring) {
        // The hoop stress's share −σ_θθ ∇r/(ρ r), with ∇r the discrete gradient of the
        // sums, which σ_rr/r and σ_rz/r reach through σ* = r σ: so that a uniform stress
        // stays in equilibrium exactly. With the exact ∇r = e_r the lattice's first
        // kernel moment (1 % short of 1 at h = 1.2 Δx) left 1 % of σ_θθ/(ρ r)
        // unbalanced, 2 m/s² outwards next to the axis of a column at rest.
        // The ∇r of this step's hoop rate (update_rates_and_stress), else (the first
        // accelerations) computed here.
        double g[4] = {0.0, 0.0, 0.0, 0.0};
        if (ring_.gradient_fresh) {
          g[0] = ring_.grad_rx[i];
          g[1] = ring_.grad_rz[i];
        } else {
          ring_gradient(i, x, x, walls_.x[0].data(), walls_.x[0].data(), g);
        }
        const double grx = g[0], grz = g[1];
        const double hoop = p_.szz[i] / (rho_i * hoop_radius(i));
        ax -= hoop * grx;
        ay -= hoop * grz;
      }
    }
    if (gas) {
      const Eigen::Vector2d a_gas =
          gas->acceleration(Eigen::Vector2d(xi, yi), rho_i, static_cast<std::size_t>(mat[i]));
      ax += a_gas.x();
      ay += a_gas.y();
    }
    ax += awx + sp.gravity_x - sp.damping * vxi;
    ay += awy + sp.gravity_y - sp.damping * vyi;
    if (side_decel > 0.0) {
      // Coulomb friction of the front and back faces (SideFaces): opposes the slip the
      // step would reach, and at most stops it, so that material the faces can hold
      // stays at rest.
      double fvx = 0.0, fvy = 0.0;
      if (moving >= 0 && xi >= face_box[0] && xi <= face_box[1] && yi >= face_box[2] &&
          yi <= face_box[3]) {
        fvx = walls_.wall_v[static_cast<std::size_t>(moving)].x();
        fvy = walls_.wall_v[static_cast<std::size_t>(moving)].y();
      }
      const double sx = vxi - fvx + dt * ax, sy = vyi - fvy + dt * ay;
      const double slip = std::sqrt(sx * sx + sy * sy);
      const double a_max = side_decel * std::max(-p_.szz[i], 0.0) / rho_i;
      if (slip > 0.0 && a_max > 0.0) {
        const double a_f = std::min(a_max, slip / dt);
        ax -= a_f * sx / slip;
        ay -= a_f * sy / slip;
      }
    }
    p_.ax[i] = ax;
    p_.ay[i] = ay;
  }
}

}  // namespace grainflow::sph
