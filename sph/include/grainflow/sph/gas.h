#pragma once
// The air in the pores: a Darcy gas phase in the quasi-static limit, on a fixed grid.
//
// A dry continuum pours into a closed die as into a vacuum. In air, every volume of
// powder entering the die pushes the same volume of air out through its mouth, and
// where the powder covers the mouth the air has to pass through it; its drag slows the
// filling (Wu, Cocks et al. 2003, die filling in air and in vacuum; Guo et al. 2011,
// coupled DEM/CFD of it). The model follows the two-phase mixture equations of
// Jackson (2000) with Darcy's law for the relative flow:
//   total volume flux   q = φ u_s + ε u_g,     ε (u_g − u_s) = −(k/μ) ∇p,
//   gas mass            ∂(ε ρ_g)/∂t + ∇·(ε ρ_g u_g) = 0,
// with φ the solid volume fraction, ε = 1 − φ the porosity, p the gauge pressure of the
// gas and k the Kozeny–Carman permeability k = d² ε³ / (180 φ²) (Carman 1937; grain
// diameter d). Air's compressibility matters over the time the pressure takes to
// diffuse across a die, ε μ L² / (k p_atm) ≈ 0.2 ms for sand in a 24 mm die, short
// against the filling (0.1 s): in that quasi-static limit the gas equation is
//   ∇·((k/μ) ∇p) = ∇·u_s,
// the pressure that drives the air displaced by the solid through the pores. The force
// of the gas on the solid per unit volume of mixture is −∇p (drag and buoyancy), which
// Darcy's law writes as the drag ε (u_g − u_s) μ/k: a particle of bulk density ρ
// accelerates by the relative flux over (k/μ) ρ, with k at its own packing ρ/ρ_s.
//
// Discretisation: cell-centred finite volumes on a square grid in plane strain, a cubic
// one in 3-D (the same equations: a face of either carries κ Δp over the distance of the
// two centres, the 5- or 7-point stencil); the solid fraction and volume flux are
// deposited from the particles bilinearly (trilinearly in 3-D; a particle's weights stay
// on its own side of a wall); the solid's velocity on a face is the two cells' volume
// fluxes over their solid fractions, which puts the volume a moving free surface
// displaces into the open-air cell beyond it; face permeabilities are harmonic means; a
// face a wall closes carries no gas, only the volume the moving wall sweeps. In plane
// strain a face is closed where a wall's polyline crosses the segment between its two
// cell centres; in 3-D, where that segment meets a wall's solid (walls3d.h: a centre
// inside it, or the solid between the two), found from the solid's signed distance.
// The grid's outer faces are at atmospheric pressure (p = 0): place them in open air, or
// inside a head space large against the die (the fill shoe's air above its powder). The
// sparse system is solved exactly (LDLT) every `every` steps; the relative fluxes it
// gives are held in between and stored in every snapshot, so that a restart reproduces
// the uninterrupted run.
//
// Threading: a gas phase is used from one thread; solve() runs serially, so its result
// does not depend on the thread count.

#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <array>
#include <cstddef>
#include <type_traits>
#include <vector>

#include "grainflow/sph/material.h"
#include "grainflow/sph/particles.h"
#include "grainflow/sph/walls.h"
#include "grainflow/sph/walls3d.h"

namespace grainflow::sph {

struct GasParams {
  bool enabled = false;
  double viscosity = 1.8e-5;  // dynamic viscosity μ of the gas [Pa s] (air at 20 °C)
  double cell = 0.002;        // grid cell size [m]
  // The grid's box [m]; its outer faces are at atmospheric pressure. z in 3-D only.
  double x_min = 0.0, x_max = 0.0, y_min = 0.0, y_max = 0.0, z_min = 0.0, z_max = 0.0;
  // The solid fraction below which the permeability stays at its value there: in open
  // air the pressure is nearly uniform, and an unbounded k would only make the system
  // ill-conditioned.
  double min_solid_fraction = 0.05;
  // Steps between solves. The total flux changes over the time the powder's drag takes
  // to bring it to the gas's speed, (k/μ) ρ ≈ 16 ms for sand, against steps of µs; the
  // drag on each particle is still evaluated every step, from its own velocity.
  int every = 10;
};

// Kozeny–Carman permeability k = d² ε³ / (180 (1 − ε)²) [m²] at solid fraction φ.
double kozeny_carman_permeability(double grain_diameter, double solid_fraction);

// The gas phase in D = 2 (plane strain, with the walls of walls.h) or D = 3 dimensions
// (with the solids of walls3d.h).
template <int D>
class DarcyGas {
  static_assert(D == 2 || D == 3);

 public:
  using Vector = Eigen::Matrix<double, D, 1>;
  using WallType = std::conditional_t<D == 2, Wall, Wall3>;
  static constexpr int dimensions = D;

  // `materials` need grain_density and grain_diameter > 0.
  DarcyGas(const GasParams& params, const std::vector<Material>& materials);

  // Solves for the pressure with the particles' positions and velocities and the walls
  // at their displacements `wall_d` moving at `wall_v` (one per wall).
  void solve(const Particles& p, const std::vector<WallType>& walls,
             const std::vector<Vector>& wall_d, const std::vector<Vector>& wall_v);

  // The gas's acceleration of a particle at x of bulk density ρ [m/s²]: Darcy's drag
  // ε (u_g − u_s) μ / k(ρ/ρ_s) per unit volume, over ρ.
  Vector acceleration(const Vector& x, double density, std::size_t material) const;
  // The gas's superficial speed relative to the solid, ε (u_g − u_s) = −(k/μ) ∇p [m/s],
  // interpolated from the faces of the point's cell (zero outside the grid).
  Vector relative_flux(const Vector& x) const;
  // ∇p at a point [Pa/m] (zero outside the grid), from the faces of the point's cell.
  Vector pressure_gradient(const Vector& x) const;

  // The state between solves (relative fluxes and pressure), for a snapshot; restore()
  // takes one back (std::invalid_argument when it is not of this grid).
  std::vector<double> state() const;
  void restore(const std::vector<double>& state);

  long cells(int axis) const { return n_[static_cast<std::size_t>(axis)]; }
  long cells_x() const { return n_[0]; }
  long cells_y() const { return n_[1]; }
  // Gauge pressure per cell [Pa], x fastest from (x_min, y_min[, z_min]): cell (i, j, k)
  // at (k n_y + j) n_x + i.
  const std::vector<double>& pressure() const { return p_; }
  const std::vector<double>& solid_fraction() const { return phi_; }
  double max_pressure() const;

 private:
  using Index = std::array<long, D>;
  std::size_t cell(const Index& c) const {
    long k = c[D - 1];
    for (int a = D - 2; a >= 0; --a)
      k = k * n_[static_cast<std::size_t>(a)] + c[static_cast<std::size_t>(a)];
    return static_cast<std::size_t>(k);
  }
  Vector centre(const Index& c) const;
  // The cell holding x and x's fraction of the way across it along each axis; false
  // outside the grid.
  bool locate(const Vector& x, Index& c, double frac[D]) const;
  void block_faces(const std::vector<WallType>& walls, const std::vector<Vector>& wall_d,
                   const std::vector<Vector>& wall_v);
  void deposit(const Particles& p);
  // Whether the face between cell `lo` and its neighbour above along `axis` is open.
  bool open(int axis, const Index& lo) const;
  // Whether cell `to` is reached from `from` by steps along the axes in `axes` (a bit
  // mask), one cell each, through open faces in some order.
  bool reachable(const Index& from, const Index& to, unsigned axes) const;
  std::size_t face_count(int axis) const;
  std::size_t face(int axis, const Index& f) const;  // f: cell index, f[axis] ≤ n

  GasParams params_;
  std::vector<double> inv_grain_density_, grain_diameter_;  // per material
  // The densest packing the permeability is taken at: 1.3 times the loosest packing's
  // fraction. A cell that walls close on three sides (the die's far edge under a passing
  // shoe wall) gathers the whole volume of the particles in it and can read φ near 1,
  // where the Kozeny–Carman permeability vanishes and the cell's pressure has no bound.
  double max_fraction_ = 0.95;
  std::array<long, D> n_{};
  Vector origin_ = Vector::Zero();
  double size_ = 1.0;
  std::vector<double> phi_, diameter_sum_, p_;
  std::array<std::vector<double>, D> j_;  // solid volume flux per cell, per axis
  // The relative flux through the faces normal to each axis: (n_a + 1) along that axis,
  // indexed as the cells with that count.
  std::array<std::vector<double>, D> flux_;
  // Per cell and axis, the face to the neighbour above: closed by a wall, and the normal
  // speed of the wall that closes it.
  std::array<std::vector<char>, D> blocked_;
  std::array<std::vector<double>, D> wall_speed_;
  // 3-D: the faces the fixed walls close, found once.
  std::array<std::vector<char>, D> fixed_blocked_;
  bool fixed_found_ = false;
  Eigen::SparseMatrix<double> matrix_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt_;
  bool analysed_ = false;
};

// The faces the walls close: polylines in plane strain, solids in 3-D (gas.cpp).
template <>
void DarcyGas<2>::block_faces(const std::vector<Wall>& walls,
                              const std::vector<Eigen::Vector2d>& wall_d,
                              const std::vector<Eigen::Vector2d>& wall_v);
template <>
void DarcyGas<3>::block_faces(const std::vector<Wall3>& walls,
                              const std::vector<Eigen::Vector3d>& wall_d,
                              const std::vector<Eigen::Vector3d>& wall_v);

extern template class DarcyGas<2>;
extern template class DarcyGas<3>;

using GasPhase = DarcyGas<2>;   // plane strain (Solver)
using GasPhase3 = DarcyGas<3>;  // 3-D (Solver3)

}  // namespace grainflow::sph
