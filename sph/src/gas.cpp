#include "grainflow/sph/gas.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace grainflow::sph {

namespace {

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
}

// Whether segments pq and ab cross. Half-open: a point on the other's line counts as on
// its negative side, so a wall that ends exactly on a line between cell centres blocks
// the face on one side of its end and not on both.
bool segments_cross(const Eigen::Vector2d& p, const Eigen::Vector2d& q, const Eigen::Vector2d& a,
                    const Eigen::Vector2d& b) {
  const bool a_side = cross(p, q, a) > 0.0, b_side = cross(p, q, b) > 0.0;
  const bool p_side = cross(a, b, p) > 0.0, q_side = cross(a, b, q) > 0.0;
  return a_side != b_side && p_side != q_side;
}

}  // namespace

double kozeny_carman_permeability(double grain_diameter, double solid_fraction) {
  const double eps = 1.0 - solid_fraction;
  return grain_diameter * grain_diameter * eps * eps * eps /
         (180.0 * solid_fraction * solid_fraction);
}

namespace {

// The particles' coordinate and velocity along an axis.
const std::vector<double>& coordinate(const Particles& p, int axis) {
  return axis == 0 ? p.x : axis == 1 ? p.y : p.z;
}
const std::vector<double>& velocity(const Particles& p, int axis) {
  return axis == 0 ? p.vx : axis == 1 ? p.vy : p.vz;
}

}  // namespace

template <int D>
DarcyGas<D>::DarcyGas(const GasParams& params, const std::vector<Material>& materials)
    : params_(params) {
  if (!(params.cell > 0.0) || !(params.x_max > params.x_min) || !(params.y_max > params.y_min) ||
      (D == 3 && !(params.z_max > params.z_min)))
    throw std::invalid_argument("gas phase: the grid needs a cell size > 0 and a box");
  if (!(params.viscosity > 0.0))
    throw std::invalid_argument("gas phase: the viscosity must be > 0");
  max_fraction_ = 0.95;
  for (const Material& m : materials) {
    if (!(m.grain_density > m.density) || !(m.grain_diameter > 0.0))
      throw std::invalid_argument("gas phase: material '" + m.name +
                                  "' needs a grain density above its bulk density and a "
                                  "grain diameter > 0");
    inv_grain_density_.push_back(1.0 / m.grain_density);
    grain_diameter_.push_back(m.grain_diameter);
    max_fraction_ = std::min(max_fraction_, 1.3 * m.density / m.grain_density);
  }
  size_ = params.cell;
  const double lo[3] = {params.x_min, params.y_min, params.z_min};
  const double hi[3] = {params.x_max, params.y_max, params.z_max};
  std::size_t n = 1;
  for (std::size_t a = 0; a < D; ++a) {
    origin_[static_cast<Eigen::Index>(a)] = lo[a];
    n_[a] = std::max(1L, std::lround((hi[a] - lo[a]) / size_));
    n *= static_cast<std::size_t>(n_[a]);
  }
  phi_.assign(n, 0.0);
  diameter_sum_.assign(n, 0.0);
  p_.assign(n, 0.0);
  for (std::size_t a = 0; a < D; ++a) {
    j_[a].assign(n, 0.0);
    blocked_[a].assign(n, 0);
    wall_speed_[a].assign(n, 0.0);
  }
  matrix_.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
}

template <int D>
typename DarcyGas<D>::Vector DarcyGas<D>::centre(const Index& c) const {
  Vector x;
  for (std::size_t a = 0; a < D; ++a)
    x[static_cast<Eigen::Index>(a)] =
        origin_[static_cast<Eigen::Index>(a)] + (static_cast<double>(c[a]) + 0.5) * size_;
  return x;
}

template <int D>
bool DarcyGas<D>::open(int axis, const Index& lo) const {
  for (std::size_t a = 0; a < D; ++a)
    if (lo[a] < 0 || lo[a] + (static_cast<int>(a) == axis ? 1 : 0) >= n_[a])
      return false;
  return !blocked_[static_cast<std::size_t>(axis)][cell(lo)];
}

template <int D>
bool DarcyGas<D>::reachable(const Index& from, const Index& to, unsigned axes) const {
  if (axes == 0)
    return true;
  for (int a = 0; a < D; ++a) {
    if (!(axes & (1u << a)))
      continue;
    const auto s = static_cast<std::size_t>(a);
    Index next = from;
    next[s] = to[s];
    Index lo = from;
    lo[s] = std::min(from[s], to[s]);
    if (open(a, lo) && reachable(next, to, axes & ~(1u << a)))
      return true;
  }
  return false;
}

template <int D>
std::size_t DarcyGas<D>::face_count(int axis) const {
  std::size_t n = 1;
  for (int a = 0; a < D; ++a)
    n *= static_cast<std::size_t>(n_[static_cast<std::size_t>(a)] + (a == axis ? 1 : 0));
  return n;
}

template <int D>
std::size_t DarcyGas<D>::face(int axis, const Index& f) const {
  long k = 0;
  for (int a = D - 1; a >= 0; --a)
    k = k * (n_[static_cast<std::size_t>(a)] + (a == axis ? 1 : 0)) +
        f[static_cast<std::size_t>(a)];
  return static_cast<std::size_t>(k);
}

template <>
void DarcyGas<2>::block_faces(const std::vector<Wall>& walls,
                              const std::vector<Eigen::Vector2d>& wall_d,
                              const std::vector<Eigen::Vector2d>& wall_v) {
  for (std::size_t a = 0; a < 2; ++a) {
    std::fill(blocked_[a].begin(), blocked_[a].end(), 0);
    std::fill(wall_speed_[a].begin(), wall_speed_[a].end(), 0.0);
  }
  const auto index = [&](double v, double origin) {
    return static_cast<long>(std::floor((v - origin) / size_ - 0.5));
  };
  const long nx = n_[0], ny = n_[1];
  for (std::size_t w = 0; w < walls.size(); ++w) {
    const auto& pts = walls[w].points;
    for (std::size_t s = 0; s + 1 < pts.size(); ++s) {
      const Eigen::Vector2d a = pts[s] + wall_d[w], b = pts[s + 1] + wall_d[w];
      // The faces whose centre-to-centre segments can meet ab: one cell beyond its box.
      const long i0 = std::max(0L, index(std::min(a.x(), b.x()), origin_.x()));
      const long i1 = std::min(nx - 1, index(std::max(a.x(), b.x()), origin_.x()) + 1);
      const long j0 = std::max(0L, index(std::min(a.y(), b.y()), origin_.y()));
      const long j1 = std::min(ny - 1, index(std::max(a.y(), b.y()), origin_.y()) + 1);
      for (long j = j0; j <= j1; ++j)
        for (long i = i0; i <= i1; ++i) {
          const std::size_t c = cell({i, j});
          if (i + 1 < nx && segments_cross(centre({i, j}), centre({i + 1, j}), a, b)) {
            blocked_[0][c] = 1;
            wall_speed_[0][c] = wall_v[w].x();
          }
          if (j + 1 < ny && segments_cross(centre({i, j}), centre({i, j + 1}), a, b)) {
            blocked_[1][c] = 1;
            wall_speed_[1][c] = wall_v[w].y();
          }
        }
    }
  }
}

template <>
void DarcyGas<3>::block_faces(const std::vector<Wall3>& walls,
                              const std::vector<Eigen::Vector3d>& wall_d,
                              const std::vector<Eigen::Vector3d>& wall_v) {
  const double h = size_;
  // A face is closed by a solid its centre-to-centre segment meets: a centre inside it
  // (a distance ≤ 0: a point on the surface counts as inside), or the solid between two
  // centres outside it (a plate thinner than a cell). A signed distance changes by at
  // most the length moved, so centres whose distances add up to more than a cell have
  // none of the solid between them; otherwise the segment is walked in steps of the
  // distance to the surface, which never step over it (at least 10⁻³ of a cell, so that
  // a segment grazing the surface ends). Distances are needed only within two cells of
  // the surface (a mesh's search stops there; a centre deep inside a solid then reads
  // as outside, but every face from it to the surface's cells is closed, and the cells
  // inside a solid get no source from a fixed one).
  const double within = 2.0 * h;
  const auto mark = [&](std::size_t w, std::array<std::vector<char>, 3>& blocked, bool set_speed) {
    const Wall3& wall = walls[w];
    const Eigen::Vector3d d = wall_d[w];
    // The cells whose faces the solid can close: a cell beyond its box where it is bounded.
    Index lo{0, 0, 0}, hi{n_[0] - 1, n_[1] - 1, n_[2] - 1};
    const bool bounded = (wall.shape == Wall3::Shape::box || wall.shape == Wall3::Shape::mesh) &&
                         !wall.material_inside;
    if (bounded) {
      const Eigen::Vector3d bmin =
          (wall.shape == Wall3::Shape::box ? wall.min : wall.mesh->min()) + d;
      const Eigen::Vector3d bmax =
          (wall.shape == Wall3::Shape::box ? wall.max : wall.mesh->max()) + d;
      for (std::size_t a = 0; a < 3; ++a) {
        const auto e = static_cast<Eigen::Index>(a);
        lo[a] = std::max(0L, static_cast<long>(std::floor((bmin[e] - origin_[e]) / h - 0.5)) - 1);
        hi[a] = std::min(n_[a] - 1,
                         static_cast<long>(std::floor((bmax[e] - origin_[e]) / h - 0.5)) + 2);
        if (lo[a] > hi[a])
          return;
      }
    }
    const long sx = hi[0] - lo[0] + 1, sy = hi[1] - lo[1] + 1, sz = hi[2] - lo[2] + 1;
    std::vector<double> dist(static_cast<std::size_t>(sx * sy * sz));
    const auto at = [&](long i, long j, long k) -> double& {
      return dist[static_cast<std::size_t>(((k - lo[2]) * sy + (j - lo[1])) * sx + (i - lo[0]))];
    };
    for (long k = lo[2]; k <= hi[2]; ++k)
      for (long j = lo[1]; j <= hi[1]; ++j)
        for (long i = lo[0]; i <= hi[0]; ++i)
          at(i, j, k) = surface_distance(wall, centre({i, j, k}) - d, within).distance;
    const auto meets = [&](const Eigen::Vector3d& a, double da, double db, int axis) {
      if (!(da > 0.0) || !(db > 0.0))
        return true;
      if (da + db > h)
        return false;
      for (double t = da; t < h - db;) {
        Eigen::Vector3d s = a;
        s[axis] += t;
        const double ds = surface_distance(wall, s - d, within).distance;
        if (!(ds > 0.0))
          return true;
        t += std::max(ds, 1e-3 * h);
      }
      return false;
    };
    for (long k = lo[2]; k <= hi[2]; ++k)
      for (long j = lo[1]; j <= hi[1]; ++j)
        for (long i = lo[0]; i <= hi[0]; ++i) {
          const Index c{i, j, k};
          const double dc = at(i, j, k);
          const std::size_t ci = cell(c);
          for (int axis = 0; axis < 3; ++axis) {
            Index up = c;
            up[static_cast<std::size_t>(axis)] += 1;
            if (up[static_cast<std::size_t>(axis)] > hi[static_cast<std::size_t>(axis)])
              continue;
            if (!meets(centre(c), dc, at(up[0], up[1], up[2]), axis))
              continue;
            blocked[static_cast<std::size_t>(axis)][ci] = 1;
            if (set_speed)
              wall_speed_[static_cast<std::size_t>(axis)][ci] = wall_v[w][axis];
          }
        }
  };
  // The fixed solids close the same faces at every solve; a moving one's swept volume
  // is its speed through the faces it closes.
  if (!fixed_found_) {
    for (std::size_t a = 0; a < 3; ++a)
      fixed_blocked_[a].assign(phi_.size(), 0);
    for (std::size_t w = 0; w < walls.size(); ++w)
      if (!walls[w].motion.moves())
        mark(w, fixed_blocked_, false);
    fixed_found_ = true;
  }
  for (std::size_t a = 0; a < 3; ++a) {
    blocked_[a] = fixed_blocked_[a];
    std::fill(wall_speed_[a].begin(), wall_speed_[a].end(), 0.0);
  }
  for (std::size_t w = 0; w < walls.size(); ++w)
    if (walls[w].motion.moves())
      mark(w, blocked_, true);
}

template <int D>
void DarcyGas<D>::deposit(const Particles& p) {
  std::fill(phi_.begin(), phi_.end(), 0.0);
  for (std::size_t a = 0; a < D; ++a)
    std::fill(j_[a].begin(), j_[a].end(), 0.0);
  std::fill(diameter_sum_.begin(), diameter_sum_.end(), 0.0);
  double cell_volume = 1.0;
  for (int a = 0; a < D; ++a)
    cell_volume *= size_;
  const double inv_volume = 1.0 / cell_volume;
  constexpr int kCorners = 1 << D;
  for (std::size_t k = 0; k < p.size(); ++k) {
    Index own{}, base{};
    double frac[D];
    bool inside = true;
    for (std::size_t a = 0; a < D; ++a) {
      const double x = coordinate(p, static_cast<int>(a))[k];
      const double o = origin_[static_cast<Eigen::Index>(a)];
      own[a] = static_cast<long>(std::floor((x - o) / size_));
      inside = inside && own[a] >= 0 && own[a] < n_[a];
      const double g = (x - o) / size_ - 0.5;
      base[a] = static_cast<long>(std::floor(g));
      frac[a] = g - static_cast<double>(base[a]);
    }
    if (!inside)
      continue;
    // Bi- or trilinear weights, kept to the cells reachable from the particle's own cell
    // without crossing a wall: powder inside a die wall does not leak into the cells
    // behind it.
    Index corner[kCorners];
    double w[kCorners];
    double sum = 0.0;
    for (int q = 0; q < kCorners; ++q) {
      w[q] = 1.0;
      unsigned axes = 0;
      bool in_grid = true;
      for (std::size_t a = 0; a < D; ++a) {
        const bool upper = (q >> a) & 1;
        corner[q][a] = base[a] + (upper ? 1 : 0);
        w[q] *= upper ? frac[a] : 1.0 - frac[a];
        in_grid = in_grid && corner[q][a] >= 0 && corner[q][a] < n_[a];
        if (corner[q][a] != own[a])
          axes |= 1u << a;
      }
      if (!in_grid || !reachable(own, corner[q], axes))
        w[q] = 0.0;
      sum += w[q];
    }
    if (!(sum > 0.0))
      continue;
    const auto mat = static_cast<std::size_t>(p.material[k]);
    const double vs = p.mass[k] * inv_grain_density_[mat] * inv_volume;
    for (int q = 0; q < kCorners; ++q) {
      if (w[q] == 0.0)
        continue;
      const std::size_t c = cell(corner[q]);
      const double f = vs * w[q] / sum;
      phi_[c] += f;
      for (std::size_t a = 0; a < D; ++a)
        j_[a][c] += f * velocity(p, static_cast<int>(a))[k];
      diameter_sum_[c] += f * grain_diameter_[mat];
    }
  }
}

template <int D>
void DarcyGas<D>::solve(const Particles& p, const std::vector<WallType>& walls,
                        const std::vector<Vector>& wall_d, const std::vector<Vector>& wall_v) {
  block_faces(walls, wall_d, wall_v);
  deposit(p);
  const std::size_t n = phi_.size();
  // Permeability over viscosity per cell.
  std::vector<double> kappa(n);
  const double d_default = grain_diameter_.empty() ? 1e-3 : grain_diameter_[0];
  for (std::size_t c = 0; c < n; ++c) {
    const double phi = std::min(std::max(phi_[c], params_.min_solid_fraction), max_fraction_);
    const double d = phi_[c] > 0.0 ? diameter_sum_[c] / phi_[c] : d_default;
    kappa[c] = kozeny_carman_permeability(d, phi) / params_.viscosity;
  }
  // The solid's velocity on a face: the two cells' solid volume fluxes over their solid
  // fractions, (J_a + J_b)/(φ_a + φ_b). At the powder's edge, where the grid smears φ
  // over a cell or two, the face to the open air then carries the powder's own velocity
  // and the volume it displaces appears in the open-air cell, whose air moves aside at
  // no pressure; an average of the cells' velocities J/φ would put that source inside
  // the edge cell, of low permeability, and raise a spurious pressure at every free
  // surface that moves (a collapsing sand column lost half its kinetic energy to it).
  const auto solid_velocity = [&](const std::vector<double>& j, std::size_t a, std::size_t b) {
    const double phi = phi_[a] + phi_[b];
    return phi > 0.0 ? (j[a] + j[b]) / phi : 0.0;
  };
  // Each face's equation divided by its area over the centres' distance (h in plane
  // strain per unit depth, h² / h in 3-D): κ Δp against the swept u h.
  const double h = size_;
  std::vector<Eigen::Triplet<double>> t;
  t.reserve((2 * D + 1) * n);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
  std::vector<double> diag(n, 0.0);
  const auto add_face = [&](std::size_t a, std::size_t b, bool blocked, double wall_speed,
                            const std::vector<double>& j, bool in_pattern) {
    double coef = 0.0, u = wall_speed;
    if (!blocked) {
      coef = 2.0 * kappa[a] * kappa[b] / (kappa[a] + kappa[b]);
      u = solid_velocity(j, a, b);
    }
    diag[a] += coef;
    diag[b] += coef;
    // Kept even when zero, so that every step's matrix has the same pattern; in 3-D a
    // face a fixed solid closes is zero at every solve and left out, so that the cells
    // inside the solids do not tie the rest together (the open region's factor alone
    // is about a third of the whole box's).
    if (in_pattern) {
      t.emplace_back(static_cast<int>(a), static_cast<int>(b), -coef);
      t.emplace_back(static_cast<int>(b), static_cast<int>(a), -coef);
    }
    rhs[static_cast<Eigen::Index>(a)] -= u * h;
    rhs[static_cast<Eigen::Index>(b)] += u * h;
  };
  // The cells in storage order (x fastest), each with its faces to the neighbours above.
  Index idx{};
  std::array<std::size_t, D> stride{};
  stride[0] = 1;
  for (std::size_t a = 1; a < D; ++a)
    stride[a] = stride[a - 1] * static_cast<std::size_t>(n_[a - 1]);
  for (std::size_t c = 0; c < n; ++c) {
    for (std::size_t a = 0; a < D; ++a)
      if (idx[a] + 1 < n_[a])
        add_face(c, c + stride[a], blocked_[a][c] != 0, wall_speed_[a][c], j_[a],
                 D == 2 || !fixed_blocked_[a][c]);
    // The grid's outer faces are at atmospheric pressure, half a cell from the centre.
    const auto edge = [&](double u_out) {
      diag[c] += 2.0 * kappa[c];
      rhs[static_cast<Eigen::Index>(c)] -= u_out * h;
    };
    for (std::size_t a = 0; a < D; ++a) {
      if (idx[a] == 0)
        edge(-solid_velocity(j_[a], c, c));
      if (idx[a] == n_[a] - 1)
        edge(solid_velocity(j_[a], c, c));
    }
    for (std::size_t a = 0; a < D; ++a) {
      if (++idx[a] < n_[a])
        break;
      idx[a] = 0;
    }
  }
  // A cell walled in on every side would make the system singular: a conductance far
  // below any real one ties it to the atmosphere.
  const double tie =
      1e-10 * kozeny_carman_permeability(d_default, params_.min_solid_fraction) / params_.viscosity;
  for (std::size_t c = 0; c < n; ++c)
    t.emplace_back(static_cast<int>(c), static_cast<int>(c), diag[c] + tie);
  matrix_.setFromTriplets(t.begin(), t.end());
  if (!analysed_) {
    ldlt_.analyzePattern(matrix_);
    analysed_ = true;
  }
  ldlt_.factorize(matrix_);
  if (ldlt_.info() != Eigen::Success)
    throw std::runtime_error("gas phase: the pressure system could not be factorised");
  const Eigen::VectorXd x = ldlt_.solve(rhs);
  for (std::size_t c = 0; c < n; ++c)
    p_[c] = x[static_cast<Eigen::Index>(c)];
  // The gas's flux relative to the solid, ε (u_g − u_s) = −(k/μ) ∇p, through every face:
  // zero through a wall; on the grid's edge the atmosphere is half a cell away. With the
  // solid's displaced volume put where the solid goes (above), this flux runs undiminished
  // through the powder's smeared edge into the open-air cell beyond, so the grains at a
  // falling plug's lower edge feel the same drag as those inside it; and where the
  // powder slides along its free surface it is zero, as it should be.
  const auto darcy = [&](std::size_t a, std::size_t b) {
    return -2.0 * kappa[a] * kappa[b] / (kappa[a] + kappa[b]) * (p_[b] - p_[a]) / h;
  };
  for (int axis = 0; axis < D; ++axis) {
    const auto s = static_cast<std::size_t>(axis);
    flux_[s].assign(face_count(axis), 0.0);
    Index f{};
    for (std::size_t q = 0; q < flux_[s].size(); ++q) {
      double value = 0.0;
      if (f[s] == 0 || f[s] == n_[s]) {
        Index c = f;
        c[s] = f[s] == 0 ? 0 : n_[s] - 1;
        value = (f[s] == 0 ? -1.0 : 1.0) * 2.0 * kappa[cell(c)] * p_[cell(c)] / h;
      } else {
        Index lo = f;
        lo[s] -= 1;
        if (open(axis, lo))
          value = darcy(cell(lo), cell(f));
      }
      flux_[s][face(axis, f)] = value;
      for (std::size_t a = 0; a < D; ++a) {
        if (++f[a] < n_[a] + (a == s ? 1 : 0))
          break;
        f[a] = 0;
      }
    }
  }
}

template <int D>
bool DarcyGas<D>::locate(const Vector& x, Index& c, double frac[D]) const {
  for (std::size_t a = 0; a < D; ++a) {
    const auto e = static_cast<Eigen::Index>(a);
    const double g = (x[e] - origin_[e]) / size_;
    c[a] = static_cast<long>(std::floor(g));
    if (c[a] < 0 || c[a] >= n_[a])
      return false;
    frac[a] = g - static_cast<double>(c[a]);
  }
  return true;
}

template <int D>
typename DarcyGas<D>::Vector DarcyGas<D>::relative_flux(const Vector& x) const {
  Index c{};
  double frac[D];
  if (!locate(x, c, frac))
    return Vector::Zero();
  Vector r;
  for (int axis = 0; axis < D; ++axis) {
    const auto s = static_cast<std::size_t>(axis);
    Index up = c;
    up[s] += 1;
    const std::vector<double>& f = flux_[s];
    r[axis] = (1.0 - frac[s]) * f[face(axis, c)] + frac[s] * f[face(axis, up)];
  }
  return r;
}

template <int D>
typename DarcyGas<D>::Vector DarcyGas<D>::acceleration(const Vector& x, double density,
                                                       std::size_t material) const {
  // Darcy's drag on the solid per unit volume of mixture is ε (u_g − u_s) / (k/μ), with
  // k at the particle's own packing (the grid's φ is smeared at the powder's edge).
  const double phi = std::min(density * inv_grain_density_[material], max_fraction_);
  const double kappa = kozeny_carman_permeability(grain_diameter_[material],
                                                  std::max(phi, params_.min_solid_fraction)) /
                       params_.viscosity;
  return relative_flux(x) / (kappa * density);
}

template <int D>
typename DarcyGas<D>::Vector DarcyGas<D>::pressure_gradient(const Vector& x) const {
  Index c{};
  double frac[D];
  if (!locate(x, c, frac))
    return Vector::Zero();
  const double pc = p_[cell(c)];
  // One-sided gradients on the cell's faces: to the neighbour where the face is open, to
  // the atmosphere half a cell away on the grid's edge, none through a wall.
  const auto side = [&](bool edge, bool open_face, double neighbour, double sign, double& g) {
    if (edge) {
      g = sign * (0.0 - pc) / (0.5 * size_);
      return true;
    }
    if (open_face) {
      g = sign * (neighbour - pc) / size_;
      return true;
    }
    return false;
  };
  const auto blend = [](bool has_lo, double lo, bool has_hi, double hi, double f) {
    if (has_lo && has_hi)
      return (1.0 - f) * lo + f * hi;
    return has_lo ? lo : has_hi ? hi : 0.0;
  };
  Vector r;
  for (int axis = 0; axis < D; ++axis) {
    const auto s = static_cast<std::size_t>(axis);
    Index below = c, above = c;
    below[s] -= 1;
    above[s] += 1;
    double g_lo = 0.0, g_hi = 0.0;
    const bool lo =
        side(c[s] == 0, open(axis, below), c[s] > 0 ? p_[cell(below)] : 0.0, -1.0, g_lo);
    const bool hi =
        side(c[s] == n_[s] - 1, open(axis, c), c[s] + 1 < n_[s] ? p_[cell(above)] : 0.0, 1.0, g_hi);
    r[axis] = blend(lo, g_lo, hi, g_hi, frac[s]);
  }
  return r;
}

template <int D>
std::vector<double> DarcyGas<D>::state() const {
  std::vector<double> s;
  for (const auto& f : flux_)
    s.insert(s.end(), f.begin(), f.end());
  s.insert(s.end(), p_.begin(), p_.end());
  return s;
}

template <int D>
void DarcyGas<D>::restore(const std::vector<double>& state) {
  std::size_t expected = p_.size();
  for (int a = 0; a < D; ++a)
    expected += face_count(a);
  if (state.size() != expected)
    throw std::invalid_argument("gas phase: a stored state of " + std::to_string(state.size()) +
                                " values does not fit this grid");
  auto at = state.begin();
  for (int a = 0; a < D; ++a) {
    const auto count = static_cast<std::ptrdiff_t>(face_count(a));
    flux_[static_cast<std::size_t>(a)].assign(at, at + count);
    at += count;
  }
  p_.assign(at, state.end());
}

template <int D>
double DarcyGas<D>::max_pressure() const {
  double m = 0.0;
  for (double v : p_)
    m = std::max(m, v);
  return m;
}

template class DarcyGas<2>;
template class DarcyGas<3>;

}  // namespace grainflow::sph
