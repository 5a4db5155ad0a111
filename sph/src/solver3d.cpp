#include "grainflow/sph/solver3d.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <unordered_set>
#include <utility>

#include "grainflow/common/simd_clones.h"
#include "pair_lanes.h"
#include "pair_terms.h"
#include "particle_steps.h"

namespace grainflow::sph {

namespace {

enum Component { XX, YY, ZZ, XY, XZ, YZ };

// The material pair sums run over the rows in lanes of four, as in 2-D (pair_lanes.h).
using lanes::Double4;
using lanes::Gather4;
using lanes::kLanes;
using lanes::lane_sum;
using lanes::load4;
using lanes::padded;

// Artificial stress (Gray, Monaghan & Swift 2001) in 3-D: R' = −ε σ'/ρ² on each tensile
// principal stress, rotated back into the x, y, z frame.
void artificial_stress(double eps, const Stress& s, double rho, double r[6]) {
  // No principal stress is tensile where every Gershgorin disc lies at or below zero (the
  // usual state under gravity): R = 0 without the eigen-decomposition.
  const double bound = std::max({s.xx + std::abs(s.xy) + std::abs(s.xz),
                                 s.yy + std::abs(s.xy) + std::abs(s.yz),
                                 s.zz + std::abs(s.xz) + std::abs(s.yz)});
  if (bound <= 0.0) {
    std::fill(r, r + 6, 0.0);
    return;
  }
  Eigen::Matrix3d m;
  m << s.xx, s.xy, s.xz, s.xy, s.yy, s.yz, s.xz, s.yz, s.zz;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(m);
  const Eigen::Vector3d l = es.eigenvalues();
  if (l.maxCoeff() <= 0.0) {
    std::fill(r, r + 6, 0.0);
    return;
  }
  const double k = -eps / (rho * rho);
  const Eigen::Vector3d rl(l[0] > 0.0 ? k * l[0] : 0.0, l[1] > 0.0 ? k * l[1] : 0.0,
                           l[2] > 0.0 ? k * l[2] : 0.0);
  const Eigen::Matrix3d& q = es.eigenvectors();
  const Eigen::Matrix3d rm = q * rl.asDiagonal() * q.transpose();
  r[XX] = rm(0, 0);
  r[YY] = rm(1, 1);
  r[ZZ] = rm(2, 2);
  r[XY] = rm(0, 1);
  r[XZ] = rm(0, 2);
  r[YZ] = rm(1, 2);
}

// Lᵢ = Σⱼ Vⱼ (vⱼ − vᵢ) ⊗ ∇ᵢWᵢⱼ over a material row (Vⱼ = mⱼ/ρⱼ, ∇ᵢWᵢⱼ = Fᵢⱼ (xᵢ − xⱼ)),
// l row-major.
GRAINFLOW_SIMD_CLONES
void material_velocity_gradient(const double* x, const double* y, const double* z,
                                const double* vx, const double* vy, const double* vz,
                                const double* volume, std::size_t i, const std::uint32_t* index,
                                const double* factor, std::size_t count, double l[9]) {
  const double xi = x[i], yi = y[i], zi = z[i], vxi = vx[i], vyi = vy[i], vzi = vz[i];
  Double4 l00 = {}, l01 = {}, l02 = {}, l10 = {}, l11 = {}, l12 = {}, l20 = {}, l21 = {},
          l22 = {};
  for (std::size_t q = 0; q < count; q += kLanes) {
    Gather4 at;
    std::memcpy(at.j, index + q, sizeof at.j);
    const Double4 f = load4(factor + q);
    const Double4 gx = (xi - at(x)) * f, gy = (yi - at(y)) * f, gz = (zi - at(z)) * f;
    const Double4 vol = at(volume);
    const Double4 dvx = vol * (at(vx) - vxi), dvy = vol * (at(vy) - vyi),
                  dvz = vol * (at(vz) - vzi);
    l00 += dvx * gx;
    l01 += dvx * gy;
    l02 += dvx * gz;
    l10 += dvy * gx;
    l11 += dvy * gy;
    l12 += dvy * gz;
    l20 += dvz * gx;
    l21 += dvz * gy;
    l22 += dvz * gz;
  }
  const Double4* sums[9] = {&l00, &l01, &l02, &l10, &l11, &l12, &l20, &l21, &l22};
  for (int c = 0; c < 9; ++c)
    l[c] = lane_sum(*sums[c]);
}

// The constants of the momentum pair term.
struct MomentumConstants {
  pair_terms::Viscosity viscosity;
  double inv_wdx;
  bool artificial_stress;
};

// The fields of four records side by side, lane l from record l: each record is read as
// whole blocks of four fields (one load each), and each block of the four records
// transposed in registers (detail::PairField3's layout), not gathered field by field.
template <class Field>
struct Records4 {
  static constexpr std::size_t kBlocks = sizeof(Field) / sizeof(Double4);
  Double4 v[kBlocks * kLanes];  // v[4 b + f]: field f of block b, one lane per record

  Records4(const Field* field, const std::uint32_t* j)
      : Records4(field, j, std::make_index_sequence<kBlocks>{}) {}
  // The field at byte offset `offset` of a record.
  const Double4& operator[](std::size_t offset) const { return v[offset / sizeof(double)]; }

 private:
  // The blocks unrolled at compile time, so that they stay in registers (a block
  // bounced through the stack stalls on store forwarding).
  template <std::size_t... B>
  Records4(const Field* field, const std::uint32_t* j, std::index_sequence<B...>) {
    const char* r[kLanes] = {
        reinterpret_cast<const char*>(field + j[0]), reinterpret_cast<const char*>(field + j[1]),
        reinterpret_cast<const char*>(field + j[2]), reinterpret_cast<const char*>(field + j[3])};
    (transpose(r, B), ...);
  }
  void transpose(const char* const* r, std::size_t b) {
    const std::size_t o = b * sizeof(Double4);
    const Double4 a0 = load4(r[0] + o), a1 = load4(r[1] + o), a2 = load4(r[2] + o),
                  a3 = load4(r[3] + o);
    const Double4 t0 = __builtin_shufflevector(a0, a1, 0, 4, 2, 6);
    const Double4 t1 = __builtin_shufflevector(a0, a1, 1, 5, 3, 7);
    const Double4 t2 = __builtin_shufflevector(a2, a3, 0, 4, 2, 6);
    const Double4 t3 = __builtin_shufflevector(a2, a3, 1, 5, 3, 7);
    v[4 * b + 0] = __builtin_shufflevector(t0, t2, 0, 1, 4, 5);
    v[4 * b + 1] = __builtin_shufflevector(t1, t3, 0, 1, 4, 5);
    v[4 * b + 2] = __builtin_shufflevector(t0, t2, 2, 3, 6, 7);
    v[4 * b + 3] = __builtin_shufflevector(t1, t3, 2, 3, 6, 7);
  }
};

// Σⱼ mⱼ (σᵢ/ρᵢ² + σⱼ/ρⱼ² + (Rᵢ + Rⱼ) fᵢⱼ⁴ − Πᵢⱼ I)·∇ᵢWᵢⱼ over a material row, from the
// records `field` of the particles.
GRAINFLOW_SIMD_CLONES
void material_momentum(const detail::PairField3* field, const MomentumConstants& k,
                       std::size_t i, const std::uint32_t* index, const double* factor,
                       const double* w, std::size_t count, double a[3]) {
  using Field = detail::PairField3;
  const Field& fi = field[i];
  Double4 ax = {}, ay = {}, az = {};
  for (std::size_t q = 0; q < count; q += kLanes) {
    const Records4<Field> fj(field, index + q);
    const Double4 dx = fi.x - fj[offsetof(Field, x)], dy = fi.y - fj[offsetof(Field, y)],
                  dz = fi.z - fj[offsetof(Field, z)];
    const Double4 f = load4(factor + q);
    const Double4 gx = dx * f, gy = dy * f, gz = dz * f;
    Double4 txx = fi.txx + fj[offsetof(Field, txx)], tyy = fi.tyy + fj[offsetof(Field, tyy)],
            tzz = fi.tzz + fj[offsetof(Field, tzz)], txy = fi.txy + fj[offsetof(Field, txy)],
            txz = fi.txz + fj[offsetof(Field, txz)], tyz = fi.tyz + fj[offsetof(Field, tyz)];
    if (k.artificial_stress) {
      const Double4 f4 = pair_terms::tensile_factor(load4(w + q), k.inv_wdx);
      txx += (fi.rxx + fj[offsetof(Field, rxx)]) * f4;
      tyy += (fi.ryy + fj[offsetof(Field, ryy)]) * f4;
      tzz += (fi.rzz + fj[offsetof(Field, rzz)]) * f4;
      txy += (fi.rxy + fj[offsetof(Field, rxy)]) * f4;
      txz += (fi.rxz + fj[offsetof(Field, rxz)]) * f4;
      tyz += (fi.ryz + fj[offsetof(Field, ryz)]) * f4;
    }
    // The particle itself and the null entries (dx = 0, F = 0) add exactly zero.
    const Double4 approach = (fi.vx - fj[offsetof(Field, vx)]) * dx +
                             (fi.vy - fj[offsetof(Field, vy)]) * dy +
                             (fi.vz - fj[offsetof(Field, vz)]) * dz;
    const Double4 pi = pair_terms::artificial_viscosity(
        k.viscosity, approach, dx * dx + dy * dy + dz * dz,
        Double4(-k.viscosity.alpha * 0.5 * (fi.c + fj[offsetof(Field, c)])),
        Double4(fi.rho + fj[offsetof(Field, rho)]));
    txx -= pi;
    tyy -= pi;
    tzz -= pi;
    const Double4 m = fj[offsetof(Field, m)];
    ax += m * (txx * gx + txy * gy + txz * gz);
    ay += m * (txy * gx + tyy * gy + tyz * gz);
    az += m * (txz * gx + tyz * gy + tzz * gz);
  }
  a[0] = lane_sum(ax);
  a[1] = lane_sum(ay);
  a[2] = lane_sum(az);
}

// The `count` candidates of the point (xi, yi, zi) among (px, py, pz) that lie within the
// kernel support, in the candidates' order, with F and W (kernel_factors) into index, f
// and w, which have room for all of them; returns how many there are.
GRAINFLOW_SIMD_CLONES
std::size_t filter_row(const Kernel& kernel, double xi, double yi, double zi,
                       const std::uint32_t* cand, std::size_t count, const double* px,
                       const double* py, const double* pz, std::uint32_t* index, double* f,
                       double* w) {
  const double cut2 = kernel.support() * kernel.support();
  std::size_t c = 0;
  for (std::size_t q = 0; q < count; ++q) {
    const std::uint32_t j = cand[q];
    const double dx = xi - px[j], dy = yi - py[j], dz = zi - pz[j];
    const double r2 = dx * dx + dy * dy + dz * dz;
    // Every candidate is written and the row advanced only for those within the
    // support: no branch on a test that fails for half of them.
    index[c] = j;
    w[c] = r2;
    c += r2 < cut2 ? 1 : 0;
  }
  kernel_factors(kernel, c, w, f);
  return c;
}

// The rows of `rows` from the candidates `cand` of the query points (qx, qy, qz) among
// the points (px, py, pz): those within the kernel support that skip(i, j) keeps, with
// W and F (kernel_factors), in the candidates' (index) order, padded to whole lanes with
// null entries that name `null_index(i)`; on_row(i) runs when row i is done, while it is
// still in cache.
template <class Skip, class NullIndex, class OnRow>
void filter_rows(const Kernel& kernel, const CandidateRows& cand, std::size_t n,
                 const double* qx, const double* qy, const double* qz, const double* px,
                 const double* py, const double* pz, Skip&& skip, NullIndex&& null_index,
                 OnRow&& on_row, PairRows& rows) {
  rows.offset.resize(n + 1);
  rows.offset[0] = 0;
  for (std::size_t i = 0; i < n; ++i)
    rows.offset[i + 1] = rows.offset[i] + padded(cand.offset[i + 1] - cand.offset[i]);
  rows.count.resize(n);
  const std::size_t total = rows.offset[n];
  rows.index.resize(total);
  rows.f.resize(total);
  rows.w.resize(total);
  const auto nn = static_cast<std::ptrdiff_t>(n);
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t ii = 0; ii < nn; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    const std::size_t b = rows.offset[i];
    const std::size_t c =
        skip(i) ? 0
                : filter_row(kernel, qx[i], qy[i], qz[i], cand.index.data() + cand.offset[i],
                             cand.offset[i + 1] - cand.offset[i], px, py, pz,
                             rows.index.data() + b, rows.f.data() + b, rows.w.data() + b);
    rows.count[i] = static_cast<std::uint32_t>(c);
    const std::uint32_t null = null_index(i);
    for (std::size_t q = b + c; q < b + padded(c); ++q) {
      rows.index[q] = null;
      rows.f[q] = rows.w[q] = 0.0;
    }
    on_row(i);
  }
}

}  // namespace

Solver3::Solver3(SolverSetup setup, Particles particles, double time, std::int64_t step,
                 double discharged_mass, bool accelerations_valid,
                 const std::vector<double>* gas_state)
    : SolverCore<3>(std::move(setup), std::move(particles), time, step, discharged_mass) {
  const SolverParams& sp = setup_.params;
  if (sp.geometry != Geometry::three_d || p_.dim != 3)
    throw std::invalid_argument("Solver3 runs 3-D particles (scenario.geometry = \"3d\")");
  // The dummies of every wall; a lattice point two walls claim is the first one's.
  const int layers = static_cast<int>(std::ceil(kernel_.support() / sp.spacing));
  const Domain& d = setup_.domain;
  const Box3 box{{d.x_min, d.y_min, d.z_min}, {d.x_max, d.y_max, d.z_max}};
  std::unordered_set<std::uint64_t> taken;
  std::vector<WallPoint3> points;
  auto key = [&](const WallPoint3& q) {
    auto c = [&](double v) {
      return static_cast<std::uint64_t>(std::llround(v / sp.spacing - 0.5) + (1 << 20)) &
             0x1fffff;
    };
    return (c(q.x) << 42) | (c(q.y) << 21) | c(q.z);
  };
  // Overlapping solids are their union: a wall's dummy inside an earlier wall's solid is
  // that wall's or no one's, so that a solid pushed into another (a silo's side walls into
  // its floor) leaves no dummies with the normal of a buried face. Only a solid at rest,
  // or one moving with the wall, buries its dummies: a fixed wall's dummies inside a
  // moving solid are where that solid will have gone. A moving wall's dummy whose nearest
  // surface point lies on or behind a fixed wall (the face a fill shoe's walls slide on the
  // plate with, a pusher's edge against a side wall) is dropped too: the shoe ends on the
  // plate, as a 2-D wall that does not act beyond its ends, and does not drag the die's
  // top along; the fixed wall's own dummies fill that corner.
  const std::vector<Wall3>& walls3 = setup_.walls_3d;
  for (std::size_t w = 0; w < walls3.size(); ++w)
    for (const WallPoint3& q :
         make_wall_points(walls3[w], static_cast<int>(w), sp.spacing, layers, box)) {
      const Eigen::Vector3d p(q.x, q.y, q.z);
      bool buried = false;
      for (std::size_t v = 0; v < w && !buried; ++v)
        buried = (!walls3[v].motion.moves() || walls3[v].motion == walls3[w].motion) &&
                 surface_distance(walls3[v], p).distance < 0.0;
      if (!buried && walls3[w].motion.moves()) {
        const SurfaceDistance own = surface_distance(walls3[w], p);
        const Eigen::Vector3d foot = p - own.distance * own.normal;
        for (std::size_t v = 0; v < walls3.size() && !buried; ++v)
          buried = !walls3[v].motion.moves() &&
                   surface_distance(walls3[v], foot).distance < 0.25 * sp.spacing;
      }
      if (!buried && taken.insert(key(q)).second)
        points.push_back(q);
    }
  walls_.assign(std::move(points), setup_.materials.empty() ? 1.0 : setup_.materials[0].density);
  walls_.compute_coverage(setup_.walls_3d, kernel_, sp.spacing, layers);
  if (setup_.gas.enabled) {
    for (const Wall3& w : setup_.walls_3d)
      if (std::isfinite(w.removed_at))
        throw std::invalid_argument("wall '" + w.name +
                                    "': a gate is not supported with the gas phase");
    gas_ = std::make_unique<GasPhase3>(setup_.gas, setup_.materials);
    if (accelerations_valid && gas_state) {
      gas_->restore(*gas_state);
      gas_solved_ = true;
    }
  }
  place_walls();
  if (!accelerations_valid)
    sort_particles();
  build_candidates();
  build_neighbours();
  prepare_pair_fields();
  extrapolate_wall_velocity();
  extrapolate_wall_stress();
  if (!accelerations_valid)
    compute_accelerations(sp.fixed_dt > 0.0 ? sp.fixed_dt : stable_dt());
}

double Solver3::mean_neighbours() const {
  return steps::mean_count(count_);
}

std::size_t Solver3::bytes_per_particle() const {
  const std::size_t n = std::max<std::size_t>(p_.size(), 1);
  const std::size_t pair = sizeof(std::uint32_t) + 2 * sizeof(double);
  const std::size_t candidate = sizeof(std::uint32_t);
  // Work arrays: R, m/ρ, dρ/dt, the material part of L and the positions the candidates
  // were built at (20 doubles), the momentum sum's record, the counts and row offsets.
  const std::size_t work = 20 * sizeof(double) + sizeof(PairField) +
                           3 * sizeof(std::uint32_t) + 4 * sizeof(std::size_t);
  return p_.bytes_per_particle() + work +
         ((nb_.index.size() + wall_nb_.index.size()) * pair +
          (candidates_.index.size() + wall_candidates_.index.size()) * candidate) /
             n;
}

// Where the walls are and which are there; a gate that opened leaves the candidate rows,
// rebuilt without it.
void Solver3::place_walls() {
  if (!walls_.place(setup_.walls_3d, time_))
    return;
  candidates_origin_.invalidate();
  wall_rows_.active.clear();
  for (std::size_t k = 0; k < walls_.size(); ++k)
    if (walls_.present[static_cast<std::size_t>(walls_.points[k].wall)])
      wall_rows_.active.push_back(static_cast<std::uint32_t>(k));
}

// The safeguard of the bulk, as in 2-D (solver.cpp): a particle found behind a surface is
// put back Δx/4 in front of it with its velocity into the wall removed; nearer than that
// but in front it is left to the dummies. And the contact of free grains (rigid grains of
// diameter Δx: inelastic normal impact, Coulomb impulse on the slip).
void Solver3::enforce_walls() {
  const auto n = static_cast<std::ptrdiff_t>(p_.size());
  const double gap = 0.25 * setup_.params.spacing, radius = 0.5 * setup_.params.spacing;
  std::int64_t corrections = 0;
#pragma omp parallel for schedule(static) reduction(+ : corrections)
  for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    const bool free_grain = !count_.empty() && !in_bulk(i);
    const double limit = free_grain ? radius : 0.0;
    for (std::size_t w = 0; w < setup_.walls_3d.size(); ++w) {
      if (!walls_.present[w])
        continue;
      const Wall3& wall = setup_.walls_3d[w];
      const Eigen::Vector3d x(p_.x[i], p_.y[i], p_.z[i]);
      // A moving wall's shape is its rest position: the particle is seen from there, and
      // its velocity relative to the wall's.
      const SurfaceDistance s = surface_distance(wall, x - walls_.wall_d[w], kernel_.support());
      if (!(s.distance < limit) || s.distance < -kernel_.support())
        continue;
      const Eigen::Vector3d& vw = walls_.wall_v[w];
      Eigen::Vector3d v = Eigen::Vector3d(p_.vx[i], p_.vy[i], p_.vz[i]) - vw;
      const double vn = v.dot(s.normal);
      if (vn < 0.0) {
        v -= vn * s.normal;
        if (free_grain) {
          const double slip = v.norm();
          if (slip > 0.0)
            v *= std::max(0.0, 1.0 - wall.friction * (-vn) / slip);
        }
      }
      v += vw;
      if (!free_grain) {
        const Eigen::Vector3d back = x + (gap - s.distance) * s.normal;
        p_.x[i] = back.x();
        p_.y[i] = back.y();
        p_.z[i] = back.z();
        ++corrections;
      } else if (s.distance < 0.0) {
        const Eigen::Vector3d back = x + (radius - s.distance) * s.normal;
        p_.x[i] = back.x();
        p_.y[i] = back.y();
        p_.z[i] = back.z();
      }
      p_.vx[i] = v.x();
      p_.vy[i] = v.y();
      p_.vz[i] = v.z();
    }
  }
  wall_corrections_ += corrections;
}

void Solver3::build_candidates() {
  const SolverParams& sp = setup_.params;
  const double reach = kernel_.support() + std::max(sp.neighbour_skin, 0.0) * sp.spacing;
  const std::size_t n = p_.size();
  // Cells of half the reach: the distance tests of the two passes are most of the build.
  cells_.build(p_.x.data(), p_.y.data(), p_.z.data(), n, reach, 2);
  candidates_.build(cells_, reach, n, p_.x.data(), p_.y.data(), p_.z.data(), p_.x.data(),
                    p_.y.data(), p_.z.data());
  std::vector<double> ax(wall_rows_.active.size()), ay(ax.size()), az(ax.size());
  for (std::size_t a = 0; a < wall_rows_.active.size(); ++a) {
    ax[a] = walls_.x[0][wall_rows_.active[a]];
    ay[a] = walls_.x[1][wall_rows_.active[a]];
    az[a] = walls_.x[2][wall_rows_.active[a]];
  }
  CellList3 wall_cells;
  wall_cells.build(ax.data(), ay.data(), az.data(), ax.size(), reach, 2);
  wall_candidates_.build(wall_cells, reach, n, p_.x.data(), p_.y.data(), p_.z.data(), ax.data(),
                         ay.data(), az.data());
  for (std::uint32_t& k : wall_candidates_.index)
    k = wall_rows_.active[k];  // rows sorted by active index are sorted by wall point too
  candidates_origin_.record(p_, walls_.wall_d);
}

void Solver3::build_neighbours() {
  const std::size_t n = p_.size();
  volume_.resize(n);
  count_.resize(n);
  l_material_.resize(n);
  const auto nn = static_cast<std::ptrdiff_t>(n);
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t ii = 0; ii < nn; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    volume_[i] = p_.mass[i] / p_.density[i];
  }
  // The material part of Lᵢ is summed as soon as the row is built, on the row and the
  // neighbours' positions still in cache; the wall part is added once the wall stage has
  // its velocities (update_rates_and_stress).
  filter_rows(
      kernel_, candidates_, n, p_.x.data(), p_.y.data(), p_.z.data(), p_.x.data(), p_.y.data(),
      p_.z.data(), [](std::size_t) { return false; },
      [](std::size_t i) { return static_cast<std::uint32_t>(i); },
      [this](std::size_t i) {
        count_[i] = nb_.count[i] - 1;  // not itself
        if (in_bulk(i))
          material_velocity_gradient(p_.x.data(), p_.y.data(), p_.z.data(), p_.vx.data(),
                                     p_.vy.data(), p_.vz.data(), volume_.data(), i,
                                     nb_.index.data() + nb_.begin(i),
                                     nb_.f.data() + nb_.begin(i), padded(nb_.count[i]),
                                     l_material_[i].data());
      },
      nb_);
  // Wall neighbours of the bulk particles (free grains touch walls as rigid grains).
  // Their pair terms are summed entry by entry (wall_term), never in lanes: the null
  // entries are never read.
  filter_rows(
      kernel_, wall_candidates_, n, p_.x.data(), p_.y.data(), p_.z.data(), walls_.x[0].data(),
      walls_.x[1].data(), walls_.x[2].data(), [this](std::size_t i) { return !in_bulk(i); },
      [](std::size_t) { return std::uint32_t{0}; }, [](std::size_t) {}, wall_nb_);
  // Their transpose: per wall point some particle reads (of a floor under a column, a
  // few per cent of its points), the bulk particles around it in index order, with the
  // same W. Only these points' state is extrapolated.
  std::vector<std::uint32_t>& slot = wall_rows_.slot;
  slot.assign(walls_.points.size(), 0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t q = wall_nb_.begin(i); q < wall_nb_.end(i); ++q)
      ++slot[wall_nb_.index[q]];
  wall_rows_.used.clear();
  PairRows& m = wall_rows_.material;
  m.offset.clear();
  m.count.clear();
  std::size_t total = 0;
  for (std::size_t k = 0; k < slot.size(); ++k) {
    if (slot[k] == 0)
      continue;
    wall_rows_.used.push_back(static_cast<std::uint32_t>(k));
    m.offset.push_back(total);
    m.count.push_back(0);
    total += slot[k];
    slot[k] = static_cast<std::uint32_t>(wall_rows_.used.size());  // row + 1
  }
  m.index.resize(total);
  m.w.resize(total);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t q = wall_nb_.begin(i); q < wall_nb_.end(i); ++q) {
      const std::size_t row = slot[wall_nb_.index[q]] - 1;
      const std::size_t at = m.offset[row] + m.count[row]++;
      m.index[at] = static_cast<std::uint32_t>(i);
      m.w[at] = wall_nb_.w[q];
    }
}

// Wall velocity (solver.h; Adami et al. 2012, eqs. 22–23): the Shepard average of the
// bulk's velocity, its normal part relative to the wall's mirrored (the normal velocity
// about the wall's, the tangential part kept: free slip); in an edge region the whole
// vector, 2 v_w − v̄.
void Solver3::extrapolate_wall_velocity() {
  const auto na = static_cast<std::ptrdiff_t>(wall_rows_.used.size());
  const PairRows& rows = wall_rows_.material;
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t aa = 0; aa < na; ++aa) {
    const auto a = static_cast<std::size_t>(aa);
    const std::uint32_t k = wall_rows_.used[a];
    const WallPoint3& wp = walls_.points[k];
    double sw = 0.0;
    Eigen::Vector3d e(0.0, 0.0, 0.0);
    for (std::size_t q = rows.begin(a); q < rows.end(a); ++q) {
      const std::uint32_t j = rows.index[q];
      const double w = rows.w[q];
      sw += w;
      e += w * Eigen::Vector3d(p_.vx[j], p_.vy[j], p_.vz[j]);
    }
    const Eigen::Vector3d& vw = walls_.wall_v[static_cast<std::size_t>(wp.wall)];
    if (sw > 0.0)
      e /= sw;
    const Eigen::Vector3d nrm(wp.nx, wp.ny, wp.nz);
    const Eigen::Vector3d v = wp.corner ? Eigen::Vector3d(2.0 * vw - e)
                                        : Eigen::Vector3d(e - 2.0 * (e - vw).dot(nrm) * nrm);
    walls_.v[0][k] = v.x();
    walls_.v[1][k] = v.y();
    walls_.v[2][k] = v.z();
  }
}

// Wall stress (solver.h): the Shepard average of the bulk's stress, the hydrostatic
// increment (b·n) Σ ρ (r·n) W / Σ W on the normal component (along b in an edge region),
// the shear between the normal and the wall's plane mirrored (free slip), no tension.
void Solver3::extrapolate_wall_stress() {
  const auto na = static_cast<std::ptrdiff_t>(wall_rows_.used.size());
  const PairRows& rows = wall_rows_.material;
  const SolverParams& sp = setup_.params;
  const Eigen::Vector3d g(sp.gravity_x, sp.gravity_y, sp.gravity_z);
  const double rho0 = setup_.materials.empty() ? 1.0 : setup_.materials[0].density;
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t aa = 0; aa < na; ++aa) {
    const auto a = static_cast<std::size_t>(aa);
    const std::uint32_t k = wall_rows_.used[a];
    const WallPoint3& wp = walls_.points[k];
    double sw = 0.0, srho = 0.0, s_rel = 0.0;
    Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
    Eigen::Vector3d h(0.0, 0.0, 0.0);
    for (std::size_t q = rows.begin(a); q < rows.end(a); ++q) {
      const std::uint32_t j = rows.index[q];
      const double w = rows.w[q];
      Eigen::Matrix3d sj;
      sj << p_.sxx[j], p_.sxy[j], p_.sxz[j], p_.sxy[j], p_.syy[j], p_.syz[j], p_.sxz[j],
          p_.syz[j], p_.szz[j];
      s += w * sj;
      sw += w;
      srho += p_.density[j] * w;
      s_rel += p_.density[j] * inv_rest_density_[static_cast<std::size_t>(p_.material[j])] * w;
      // r from the particle to the wall point, x_w − x_j (the (dx, dy) of 2-D).
      h += p_.density[j] * w *
           Eigen::Vector3d(walls_.x[0][k] - p_.x[j], walls_.x[1][k] - p_.y[j],
                           walls_.x[2][k] - p_.z[j]);
    }
    if (sw <= 0.0) {
      walls_.s[XX][k] = walls_.s[YY][k] = walls_.s[ZZ][k] = 0.0;
      walls_.s[XY][k] = walls_.s[XZ][k] = walls_.s[YZ][k] = 0.0;
      walls_.rho[k] = rho0;
      continue;
    }
    s /= sw;
    const Eigen::Vector3d nrm(wp.nx, wp.ny, wp.nz);
    // The body force in the wall's frame.
    const Eigen::Vector3d f = g - walls_.wall_a[static_cast<std::size_t>(wp.wall)];
    const double b = f.norm();
    if (wp.corner && b > 0.0) {
      const Eigen::Vector3d u = f / b;
      s -= (f.dot(h) / sw) * (u * u.transpose());
    } else if (!wp.corner) {
      s -= (f.dot(nrm) * h.dot(nrm) / sw) * (nrm * nrm.transpose());
      // Mirror the shear traction: σ' = σ − 2 (n⊗t + t⊗n) with t the tangential part
      // of σn (the normal and tangential-tangential parts are kept).
      const Eigen::Vector3d traction = s * nrm;
      const Eigen::Vector3d t = traction - traction.dot(nrm) * nrm;
      s -= 2.0 * (nrm * t.transpose() + t * nrm.transpose());
    }
    const double s_nn = nrm.dot(s * nrm);
    if (s_nn > 0.0)
      s -= s_nn * (nrm * nrm.transpose());
    if (!wp.corner) {
      // The normal stresses along the wall fade where the material does not cover the
      // dummy's support (WallStage::compute_coverage), as in 2-D.
      const Eigen::Matrix3d tangent = Eigen::Matrix3d::Identity() - nrm * nrm.transpose();
      s += (walls_.coverage(k, sw, s_rel) - 1.0) * (tangent * s * tangent);
    }
    walls_.s[XX][k] = s(0, 0);
    walls_.s[YY][k] = s(1, 1);
    walls_.s[ZZ][k] = s(2, 2);
    walls_.s[XY][k] = s(0, 1);
    walls_.s[XZ][k] = s(0, 2);
    walls_.s[YZ][k] = s(1, 2);
    walls_.rho[k] = srho / sw;
  }
}

void Solver3::update_rates_and_stress(double dt) {
  const SolverParams& sp = setup_.params;
  const auto n = static_cast<std::ptrdiff_t>(p_.size());
  const double wall_volume = sp.spacing * sp.spacing * sp.spacing;
  for (auto& r : r_)
    r.resize(p_.size());
  std::vector<double>& rate = rate_;
  rate.assign(p_.size(), 0.0);
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    const auto mat = static_cast<std::size_t>(p_.material[i]);
    const Material& material = setup_.materials[mat];
    if (!in_bulk(i)) {
      steps::release_free_grain<3>(material, p_, i);
      for (auto& r : r_)
        r[i] = 0.0;
      continue;
    }
    const Eigen::Vector3d xi(p_.x[i], p_.y[i], p_.z[i]), vi(p_.vx[i], p_.vy[i], p_.vz[i]);
    const std::array<double, 9>& lm = l_material_[i];  // build_neighbours
    VelocityGradient3 l;
    l << lm[0], lm[1], lm[2], lm[3], lm[4], lm[5], lm[6], lm[7], lm[8];
    for (std::size_t q = wall_nb_.begin(i); q < wall_nb_.end(i); ++q) {
      const std::uint32_t k = wall_nb_.index[q];
      const Eigen::Vector3d dv =
          Eigen::Vector3d(walls_.v[0][k], walls_.v[1][k], walls_.v[2][k]) - vi;
      const Eigen::Vector3d grad =
          wall_nb_.f[q] * (xi - Eigen::Vector3d(walls_.x[0][k], walls_.x[1][k], walls_.x[2][k]));
      l += (wall_volume * dv) * grad.transpose();
    }
    const Deformation d = deformation(l);
    Stress s = steps::stress_of<3>(p_, i);
    MaterialState state = steps::material_state(p_, i);
    update_stress(material, dp_[mat], d, dt, state, s);
    steps::store_state<3>(p_, i, state, s);
    rate[i] = -p_.density[i] * l.trace();  // continuity (solver.h), applied after the loop
    double r[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    if (sp.artificial_stress > 0.0)
      artificial_stress(sp.artificial_stress, s, p_.density[i], r);
    for (int c = 0; c < 6; ++c)
      r_[c][i] = r[c];
  }
  steps::advance_density(p_, rate.data(), dt, min_density_);
}

// What the momentum sum reads of a particle, side by side (a neighbour's fields are then
// three whole cache lines, not 21 arrays): position, velocity, ρ, c, m, σ/ρ² and R.
void Solver3::prepare_pair_fields() {
  const auto n = static_cast<std::ptrdiff_t>(p_.size());
  for (auto& r : r_)
    r.resize(p_.size(), 0.0);
  pair_.resize(p_.size());
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    PairField& f = pair_[i];
    const double inv = 1.0 / (p_.density[i] * p_.density[i]);
    f = {p_.x[i],
         p_.y[i],
         p_.z[i],
         p_.vx[i],
         p_.vy[i],
         p_.vz[i],
         p_.density[i],
         sound_speed_[static_cast<std::size_t>(p_.material[i])],
         p_.mass[i],
         p_.sxx[i] * inv,
         p_.syy[i] * inv,
         p_.szz[i] * inv,
         p_.sxy[i] * inv,
         p_.sxz[i] * inv,
         p_.syz[i] * inv,
         r_[XX][i],
         r_[YY][i],
         r_[ZZ][i],
         r_[XY][i],
         r_[XZ][i],
         r_[YZ][i],
         {0.0, 0.0, 0.0}};
  }
}

template <class OnPair>
Solver3::WallTerm Solver3::wall_term(std::size_t i, double dt, OnPair&& on_pair) const {
  const SolverParams& sp = setup_.params;
  const double h = kernel_.h, eta2 = 0.01 * h * h;
  const double wall_volume = sp.spacing * sp.spacing * sp.spacing;
  const double inv_wdx = 1.0 / w_dx_;
  const pair_terms::Viscosity viscosity{h, eta2, sp.viscosity_alpha, sp.viscosity_beta};
  const Eigen::Vector3d xi(p_.x[i], p_.y[i], p_.z[i]), vi(p_.vx[i], p_.vy[i], p_.vz[i]);
  const PairField& fi = pair_[i];
  const double rho_i = fi.rho, ci = fi.c;
  WallTerm t;
  Eigen::Vector3d nw(0.0, 0.0, 0.0), vw_sum(0.0, 0.0, 0.0);
  double mu_w = 0.0, sw = 0.0;
  for (std::size_t q = wall_nb_.begin(i); q < wall_nb_.end(i); ++q) {
    const std::uint32_t k = wall_nb_.index[q];
    const double w = wall_nb_.w[q];
    const Eigen::Vector3d dx = xi - Eigen::Vector3d(walls_.x[0][k], walls_.x[1][k], walls_.x[2][k]);
    const Eigen::Vector3d grad = wall_nb_.f[q] * dx;
    const double rho_w = walls_.rho[k], m_w = rho_w * wall_volume;
    const double inv_r2w = 1.0 / (rho_w * rho_w);
    double tm[6] = {fi.txx + walls_.s[XX][k] * inv_r2w, fi.tyy + walls_.s[YY][k] * inv_r2w,
                    fi.tzz + walls_.s[ZZ][k] * inv_r2w, fi.txy + walls_.s[XY][k] * inv_r2w,
                    fi.txz + walls_.s[XZ][k] * inv_r2w, fi.tyz + walls_.s[YZ][k] * inv_r2w};
    if (sp.artificial_stress > 0.0) {
      const double f4 = pair_terms::tensile_factor(w, inv_wdx);
      const double ri[6] = {fi.rxx, fi.ryy, fi.rzz, fi.rxy, fi.rxz, fi.ryz};
      for (int c = 0; c < 6; ++c)
        tm[c] += ri[c] * f4;
    }
    const Eigen::Vector3d vw(walls_.v[0][k], walls_.v[1][k], walls_.v[2][k]);
    const double pi = pair_terms::artificial_viscosity(
        viscosity, (vi - vw).dot(dx), dx.squaredNorm(), -sp.viscosity_alpha * ci, rho_i + rho_w);
    tm[XX] -= pi;
    tm[YY] -= pi;
    tm[ZZ] -= pi;
    const Eigen::Vector3d a =
        m_w * Eigen::Vector3d(tm[XX] * grad.x() + tm[XY] * grad.y() + tm[XZ] * grad.z(),
                              tm[XY] * grad.x() + tm[YY] * grad.y() + tm[YZ] * grad.z(),
                              tm[XZ] * grad.x() + tm[YZ] * grad.y() + tm[ZZ] * grad.z());
    on_pair(k, a);
    t.a += a;
    const WallPoint3& wp = walls_.points[k];
    nw += w * Eigen::Vector3d(wp.nx, wp.ny, wp.nz);
    mu_w += setup_.walls_3d[static_cast<std::size_t>(wp.wall)].friction * w;
    vw_sum += w * walls_.wall_v[static_cast<std::size_t>(wp.wall)];
    sw += w;
  }
  t.friction = steps::coulomb_friction<3>(t.a, nw, mu_w, vi, vw_sum, sw, dt);
  return t;
}

void Solver3::compute_accelerations(double dt) {
  prepare_pair_fields();
  const SolverParams& sp = setup_.params;
  const auto n = static_cast<std::ptrdiff_t>(p_.size());
  const double h = kernel_.h, eta2 = 0.01 * h * h, inv_wdx = 1.0 / w_dx_;
  const MomentumConstants k{
      {h, eta2, sp.viscosity_alpha, sp.viscosity_beta}, inv_wdx, sp.artificial_stress > 0.0};
  const Eigen::Vector3d g(sp.gravity_x, sp.gravity_y, sp.gravity_z);
  if (gas_ && (!gas_solved_ || step_ % std::max(setup_.gas.every, 1) == 0)) {
    gas_->solve(p_, setup_.walls_3d, walls_.wall_d, walls_.wall_v);
    gas_solved_ = true;
  }
  const GasPhase3* gas = gas_.get();
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    double am[3];
    material_momentum(pair_.data(), k, i, nb_.index.data() + nb_.begin(i),
                      nb_.f.data() + nb_.begin(i), nb_.w.data() + nb_.begin(i),
                      padded(nb_.count[i]), am);
    Eigen::Vector3d a(am[0], am[1], am[2]);
    if (in_bulk(i)) {
      const WallTerm wt = wall_term(i, dt, [](std::uint32_t, const Eigen::Vector3d&) {});
      a += wt.a + wt.friction;
    }
    if (gas)
      a += gas->acceleration(Eigen::Vector3d(p_.x[i], p_.y[i], p_.z[i]), p_.density[i],
                             static_cast<std::size_t>(p_.material[i]));
    a += g - sp.damping * Eigen::Vector3d(pair_[i].vx, pair_[i].vy, pair_[i].vz);
    p_.ax[i] = a.x();
    p_.ay[i] = a.y();
    p_.az[i] = a.z();
  }
  force_dt_ = dt;
}

Solver3::WallLoads Solver3::wall_loads() const {
  WallLoads loads;
  loads.force.assign(setup_.walls_3d.size(), Eigen::Vector3d::Zero());
  const double dt = forces_dt();
  steps::book_wall_loads<3>(
      p_.size(), p_.mass, wall_nb_, walls_.points, [&](std::size_t i) { return in_bulk(i); },
      [&](std::size_t i, const auto& on_pair) { return wall_term(i, dt, on_pair).friction; },
      loads.force, loads.base);
  return loads;
}

void Solver3::step() {
  const double dt = begin_step();
  place_walls();
  enforce_walls();
  if (discharge_outlets())
    count_.assign(p_.size(), 0);
  check_domain();
  if (resort_due())
    sort_particles();
  if (candidates_stale())
    build_candidates();
  build_neighbours();
  extrapolate_wall_velocity();
  update_rates_and_stress(dt);
  extrapolate_wall_stress();
  compute_accelerations(dt);
  end_step(dt);
}

}  // namespace grainflow::sph
