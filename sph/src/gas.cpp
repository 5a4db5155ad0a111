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

GasPhase::GasPhase(const GasParams& params, const std::vector<Material>& materials)
    : params_(params) {
  if (!(params.cell > 0.0) || !(params.x_max > params.x_min) || !(params.y_max > params.y_min))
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
  x0_ = params.x_min;
  y0_ = params.y_min;
  nx_ = std::max(1L, std::lround((params.x_max - params.x_min) / size_));
  ny_ = std::max(1L, std::lround((params.y_max - params.y_min) / size_));
  const auto n = static_cast<std::size_t>(nx_ * ny_);
  phi_.assign(n, 0.0);
  jx_.assign(n, 0.0);
  jy_.assign(n, 0.0);
  diameter_sum_.assign(n, 0.0);
  p_.assign(n, 0.0);
  blocked_x_.assign(n, 0);
  blocked_y_.assign(n, 0);
  wall_speed_x_.assign(n, 0.0);
  wall_speed_y_.assign(n, 0.0);
  matrix_.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
}

bool GasPhase::open_x(long i, long j) const {
  return i >= 0 && i + 1 < nx_ && j >= 0 && j < ny_ && !blocked_x_[cell(i, j)];
}

bool GasPhase::open_y(long i, long j) const {
  return i >= 0 && i < nx_ && j >= 0 && j + 1 < ny_ && !blocked_y_[cell(i, j)];
}

void GasPhase::block_faces(const std::vector<Wall>& walls,
                           const std::vector<Eigen::Vector2d>& wall_d,
                           const std::vector<Eigen::Vector2d>& wall_v) {
  std::fill(blocked_x_.begin(), blocked_x_.end(), 0);
  std::fill(blocked_y_.begin(), blocked_y_.end(), 0);
  std::fill(wall_speed_x_.begin(), wall_speed_x_.end(), 0.0);
  std::fill(wall_speed_y_.begin(), wall_speed_y_.end(), 0.0);
  const auto centre = [&](long i, long j) {
    return Eigen::Vector2d(x0_ + (static_cast<double>(i) + 0.5) * size_,
                           y0_ + (static_cast<double>(j) + 0.5) * size_);
  };
  const auto index = [&](double v, double origin) {
    return static_cast<long>(std::floor((v - origin) / size_ - 0.5));
  };
  for (std::size_t w = 0; w < walls.size(); ++w) {
    const auto& pts = walls[w].points;
    for (std::size_t s = 0; s + 1 < pts.size(); ++s) {
      const Eigen::Vector2d a = pts[s] + wall_d[w], b = pts[s + 1] + wall_d[w];
      // The faces whose centre-to-centre segments can meet ab: one cell beyond its box.
      const long i0 = std::max(0L, index(std::min(a.x(), b.x()), x0_));
      const long i1 = std::min(nx_ - 1, index(std::max(a.x(), b.x()), x0_) + 1);
      const long j0 = std::max(0L, index(std::min(a.y(), b.y()), y0_));
      const long j1 = std::min(ny_ - 1, index(std::max(a.y(), b.y()), y0_) + 1);
      for (long j = j0; j <= j1; ++j)
        for (long i = i0; i <= i1; ++i) {
          if (i + 1 < nx_ && segments_cross(centre(i, j), centre(i + 1, j), a, b)) {
            blocked_x_[cell(i, j)] = 1;
            wall_speed_x_[cell(i, j)] = wall_v[w].x();
          }
          if (j + 1 < ny_ && segments_cross(centre(i, j), centre(i, j + 1), a, b)) {
            blocked_y_[cell(i, j)] = 1;
            wall_speed_y_[cell(i, j)] = wall_v[w].y();
          }
        }
    }
  }
}

void GasPhase::deposit(const Particles& p) {
  std::fill(phi_.begin(), phi_.end(), 0.0);
  std::fill(jx_.begin(), jx_.end(), 0.0);
  std::fill(jy_.begin(), jy_.end(), 0.0);
  std::fill(diameter_sum_.begin(), diameter_sum_.end(), 0.0);
  const double inv_area = 1.0 / (size_ * size_);
  for (std::size_t k = 0; k < p.size(); ++k) {
    const long oi = static_cast<long>(std::floor((p.x[k] - x0_) / size_));
    const long oj = static_cast<long>(std::floor((p.y[k] - y0_) / size_));
    if (oi < 0 || oi >= nx_ || oj < 0 || oj >= ny_)
      continue;
    const double gx = (p.x[k] - x0_) / size_ - 0.5, gy = (p.y[k] - y0_) / size_ - 0.5;
    const long i0 = static_cast<long>(std::floor(gx)), j0 = static_cast<long>(std::floor(gy));
    const double fx = gx - static_cast<double>(i0), fy = gy - static_cast<double>(j0);
    // Bilinear weights, kept to the cells reachable from the particle's own cell without
    // crossing a wall: powder inside a die wall does not leak into the cells behind it.
    long ci[4], cj[4];
    double w[4];
    double sum = 0.0;
    for (int q = 0; q < 4; ++q) {
      ci[q] = i0 + (q & 1);
      cj[q] = j0 + (q >> 1);
      w[q] = ((q & 1) ? fx : 1.0 - fx) * ((q >> 1) ? fy : 1.0 - fy);
      const long di = ci[q] - oi, dj = cj[q] - oj;
      const long lo_i = std::min(oi, ci[q]), lo_j = std::min(oj, cj[q]);
      bool reachable = ci[q] >= 0 && ci[q] < nx_ && cj[q] >= 0 && cj[q] < ny_;
      if (reachable && di != 0 && dj != 0)
        reachable =
            (open_x(lo_i, oj) && open_y(ci[q], lo_j)) || (open_y(oi, lo_j) && open_x(lo_i, cj[q]));
      else if (reachable && di != 0)
        reachable = open_x(lo_i, oj);
      else if (reachable && dj != 0)
        reachable = open_y(oi, lo_j);
      if (!reachable)
        w[q] = 0.0;
      sum += w[q];
    }
    if (!(sum > 0.0))
      continue;
    const auto mat = static_cast<std::size_t>(p.material[k]);
    const double vs = p.mass[k] * inv_grain_density_[mat] * inv_area;
    for (int q = 0; q < 4; ++q) {
      if (w[q] == 0.0)
        continue;
      const std::size_t c = cell(ci[q], cj[q]);
      const double f = vs * w[q] / sum;
      phi_[c] += f;
      jx_[c] += f * p.vx[k];
      jy_[c] += f * p.vy[k];
      diameter_sum_[c] += f * grain_diameter_[mat];
    }
  }
}

void GasPhase::solve(const Particles& p, const std::vector<Wall>& walls,
                     const std::vector<Eigen::Vector2d>& wall_d,
                     const std::vector<Eigen::Vector2d>& wall_v) {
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
  const double h = size_;
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(5 * n);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
  std::vector<double> diag(n, 0.0);
  const auto face = [&](std::size_t a, std::size_t b, bool blocked, double wall_speed,
                        const std::vector<double>& j) {
    double coef = 0.0, u = wall_speed;
    if (!blocked) {
      coef = 2.0 * kappa[a] * kappa[b] / (kappa[a] + kappa[b]);
      u = solid_velocity(j, a, b);
    }
    diag[a] += coef;
    diag[b] += coef;
    // Kept even when zero, so that every step's matrix has the same pattern.
    t.emplace_back(static_cast<int>(a), static_cast<int>(b), -coef);
    t.emplace_back(static_cast<int>(b), static_cast<int>(a), -coef);
    rhs[static_cast<Eigen::Index>(a)] -= u * h;
    rhs[static_cast<Eigen::Index>(b)] += u * h;
  };
  for (long j = 0; j < ny_; ++j)
    for (long i = 0; i < nx_; ++i) {
      const std::size_t c = cell(i, j);
      if (i + 1 < nx_)
        face(c, cell(i + 1, j), blocked_x_[c] != 0, wall_speed_x_[c], jx_);
      if (j + 1 < ny_)
        face(c, cell(i, j + 1), blocked_y_[c] != 0, wall_speed_y_[c], jy_);
      // The grid's edges are at atmospheric pressure, half a cell from the centre.
      const auto edge = [&](double u_out) {
        diag[c] += 2.0 * kappa[c];
        rhs[static_cast<Eigen::Index>(c)] -= u_out * h;
      };
      if (i == 0)
        edge(-solid_velocity(jx_, c, c));
      if (i == nx_ - 1)
        edge(solid_velocity(jx_, c, c));
      if (j == 0)
        edge(-solid_velocity(jy_, c, c));
      if (j == ny_ - 1)
        edge(solid_velocity(jy_, c, c));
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
  flux_x_.assign(n + static_cast<std::size_t>(ny_), 0.0);  // face (i, j): left of cell (i, j)
  flux_y_.assign(n + static_cast<std::size_t>(nx_), 0.0);  // face (i, j): below cell (i, j)
  const auto darcy = [&](std::size_t a, std::size_t b) {
    return -2.0 * kappa[a] * kappa[b] / (kappa[a] + kappa[b]) * (p_[b] - p_[a]) / h;
  };
  for (long j = 0; j < ny_; ++j)
    for (long i = 0; i <= nx_; ++i) {
      double f = 0.0;
      if (i == 0 || i == nx_) {
        const std::size_t c = cell(i == 0 ? 0 : nx_ - 1, j);
        f = (i == 0 ? -1.0 : 1.0) * 2.0 * kappa[c] * p_[c] / h;
      } else if (open_x(i - 1, j)) {
        f = darcy(cell(i - 1, j), cell(i, j));
      }
      flux_x_[static_cast<std::size_t>(j * (nx_ + 1) + i)] = f;
    }
  for (long j = 0; j <= ny_; ++j)
    for (long i = 0; i < nx_; ++i) {
      double f = 0.0;
      if (j == 0 || j == ny_) {
        const std::size_t c = cell(i, j == 0 ? 0 : ny_ - 1);
        f = (j == 0 ? -1.0 : 1.0) * 2.0 * kappa[c] * p_[c] / h;
      } else if (open_y(i, j - 1)) {
        f = darcy(cell(i, j - 1), cell(i, j));
      }
      flux_y_[static_cast<std::size_t>(j * nx_ + i)] = f;
    }
}

Eigen::Vector2d GasPhase::relative_flux(double x, double y) const {
  const double gx = (x - x0_) / size_, gy = (y - y0_) / size_;
  const long i = static_cast<long>(std::floor(gx)), j = static_cast<long>(std::floor(gy));
  if (i < 0 || i >= nx_ || j < 0 || j >= ny_)
    return Eigen::Vector2d::Zero();
  const double fx = gx - static_cast<double>(i), fy = gy - static_cast<double>(j);
  const auto fxs = [&](long a) { return flux_x_[static_cast<std::size_t>(j * (nx_ + 1) + a)]; };
  const auto fys = [&](long b) { return flux_y_[static_cast<std::size_t>(b * nx_ + i)]; };
  return {(1.0 - fx) * fxs(i) + fx * fxs(i + 1), (1.0 - fy) * fys(j) + fy * fys(j + 1)};
}

Eigen::Vector2d GasPhase::acceleration(double x, double y, double density,
                                       std::size_t material) const {
  // Darcy's drag on the solid per unit volume of mixture is ε (u_g − u_s) / (k/μ), with
  // k at the particle's own packing (the grid's φ is smeared at the powder's edge).
  const double phi = std::min(density * inv_grain_density_[material], max_fraction_);
  const double kappa = kozeny_carman_permeability(grain_diameter_[material],
                                                  std::max(phi, params_.min_solid_fraction)) /
                       params_.viscosity;
  return relative_flux(x, y) / (kappa * density);
}

Eigen::Vector2d GasPhase::pressure_gradient(double x, double y) const {
  const double gx = (x - x0_) / size_, gy = (y - y0_) / size_;
  const long i = static_cast<long>(std::floor(gx)), j = static_cast<long>(std::floor(gy));
  if (i < 0 || i >= nx_ || j < 0 || j >= ny_)
    return Eigen::Vector2d::Zero();
  const double fx = gx - static_cast<double>(i), fy = gy - static_cast<double>(j);
  const double pc = p_[cell(i, j)];
  // One-sided gradients on the cell's faces: to the neighbour where the face is open, to
  // the atmosphere half a cell away on the grid's edge, none through a wall.
  const auto side = [&](bool edge, bool open, double neighbour, double sign, double& g) {
    if (edge) {
      g = sign * (0.0 - pc) / (0.5 * size_);
      return true;
    }
    if (open) {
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
  double gl = 0.0, gr = 0.0, gb = 0.0, gt = 0.0;
  const bool l = side(i == 0, open_x(i - 1, j), i > 0 ? p_[cell(i - 1, j)] : 0.0, -1.0, gl);
  const bool r = side(i == nx_ - 1, open_x(i, j), i + 1 < nx_ ? p_[cell(i + 1, j)] : 0.0, 1.0, gr);
  const bool b = side(j == 0, open_y(i, j - 1), j > 0 ? p_[cell(i, j - 1)] : 0.0, -1.0, gb);
  const bool t = side(j == ny_ - 1, open_y(i, j), j + 1 < ny_ ? p_[cell(i, j + 1)] : 0.0, 1.0, gt);
  return {blend(l, gl, r, gr, fx), blend(b, gb, t, gt, fy)};
}

std::vector<double> GasPhase::state() const {
  std::vector<double> s(flux_x_);
  s.insert(s.end(), flux_y_.begin(), flux_y_.end());
  s.insert(s.end(), p_.begin(), p_.end());
  return s;
}

void GasPhase::restore(const std::vector<double>& state) {
  const auto n = static_cast<std::size_t>(nx_ * ny_);
  const std::size_t fx = n + static_cast<std::size_t>(ny_), fy = n + static_cast<std::size_t>(nx_);
  if (state.size() != fx + fy + n)
    throw std::invalid_argument("gas phase: a stored state of " + std::to_string(state.size()) +
                                " values does not fit this grid");
  flux_x_.assign(state.begin(), state.begin() + static_cast<std::ptrdiff_t>(fx));
  flux_y_.assign(state.begin() + static_cast<std::ptrdiff_t>(fx),
                 state.begin() + static_cast<std::ptrdiff_t>(fx + fy));
  p_.assign(state.begin() + static_cast<std::ptrdiff_t>(fx + fy), state.end());
}

double GasPhase::max_pressure() const {
  double m = 0.0;
  for (double v : p_)
    m = std::max(m, v);
  return m;
}

}  // namespace grainflow::sph
