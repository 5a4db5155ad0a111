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
// Discretisation: cell-centred finite volumes on a square grid; the solid fraction and
// volume flux are deposited from the particles bilinearly (a particle's weights stay on
// its own side of a wall); the solid's velocity on a face is the two cells' volume
// fluxes over their solid fractions, which puts the volume a moving free surface
// displaces into the open-air cell beyond it; face permeabilities are harmonic means; a
// face a wall crosses carries no gas, only the volume the moving wall sweeps. The grid's outer
// edges are at atmospheric pressure (p = 0): place them in open air, or inside a head space large
// against the die (the fill shoe's air above its powder). The sparse system is solved
// exactly (LDLT) every `every` steps; the relative fluxes it gives are held in between
// and stored in every snapshot, so that a restart reproduces the uninterrupted run.
//
// Threading: a GasPhase is used from one thread; solve() runs serially, so its result
// does not depend on the thread count.

#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <cstddef>
#include <vector>

#include "grainflow/sph/material.h"
#include "grainflow/sph/particles.h"
#include "grainflow/sph/walls.h"

namespace grainflow::sph {

struct GasParams {
  bool enabled = false;
  double viscosity = 1.8e-5;  // dynamic viscosity μ of the gas [Pa s] (air at 20 °C)
  double cell = 0.002;        // grid cell size [m]
  // The grid's box [m]; its edges are at atmospheric pressure.
  double x_min = 0.0, x_max = 0.0, y_min = 0.0, y_max = 0.0;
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

class GasPhase {
 public:
  // `materials` need grain_density and grain_diameter > 0.
  GasPhase(const GasParams& params, const std::vector<Material>& materials);

  // Solves for the pressure with the particles' positions and velocities and the walls
  // at their displacements `wall_d` moving at `wall_v` (one per wall).
  void solve(const Particles& p, const std::vector<Wall>& walls,
             const std::vector<Eigen::Vector2d>& wall_d,
             const std::vector<Eigen::Vector2d>& wall_v);

  // The gas's acceleration of a particle at (x, y) of bulk density ρ [m/s²]: Darcy's
  // drag ε (u_g − u_s) μ / k(ρ/ρ_s) per unit volume, over ρ.
  Eigen::Vector2d acceleration(double x, double y, double density, std::size_t material) const;
  // The gas's superficial speed relative to the solid, ε (u_g − u_s) = −(k/μ) ∇p [m/s],
  // interpolated from the faces of the point's cell (zero outside the grid).
  Eigen::Vector2d relative_flux(double x, double y) const;
  // ∇p at a point [Pa/m] (zero outside the grid), from the faces of the point's cell.
  Eigen::Vector2d pressure_gradient(double x, double y) const;

  // The state between solves (relative fluxes and pressure), for a snapshot; restore()
  // takes one back (std::invalid_argument when it is not of this grid).
  std::vector<double> state() const;
  void restore(const std::vector<double>& state);

  long cells_x() const { return nx_; }
  long cells_y() const { return ny_; }
  // Gauge pressure per cell [Pa], row-major from (x_min, y_min).
  const std::vector<double>& pressure() const { return p_; }
  const std::vector<double>& solid_fraction() const { return phi_; }
  double max_pressure() const;

 private:
  std::size_t cell(long i, long j) const { return static_cast<std::size_t>(j * nx_ + i); }
  void block_faces(const std::vector<Wall>& walls, const std::vector<Eigen::Vector2d>& wall_d,
                   const std::vector<Eigen::Vector2d>& wall_v);
  void deposit(const Particles& p);
  bool open_x(long i, long j) const;  // the face between (i, j) and (i + 1, j)
  bool open_y(long i, long j) const;  // the face between (i, j) and (i, j + 1)

  GasParams params_;
  std::vector<double> inv_grain_density_, grain_diameter_;  // per material
  // The densest packing the permeability is taken at: 1.3 times the loosest packing's
  // fraction. A cell that walls close on three sides (the die's far edge under a passing
  // shoe wall) gathers the whole volume of the particles in it and can read φ near 1,
  // where the Kozeny–Carman permeability vanishes and the cell's pressure has no bound.
  double max_fraction_ = 0.95;
  long nx_ = 0, ny_ = 0;
  double x0_ = 0.0, y0_ = 0.0, size_ = 1.0;
  std::vector<double> phi_, jx_, jy_, diameter_sum_, p_;
  // The relative flux through the faces: x faces (nx + 1) × ny, y faces nx × (ny + 1).
  std::vector<double> flux_x_, flux_y_;
  // Per face: blocked by a wall, and the normal speed of the wall that blocks it.
  std::vector<char> blocked_x_, blocked_y_;
  std::vector<double> wall_speed_x_, wall_speed_y_;
  Eigen::SparseMatrix<double> matrix_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt_;
  bool analysed_ = false;
};

}  // namespace grainflow::sph
