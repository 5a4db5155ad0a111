#pragma once
// The SPH solver in three dimensions: the equations of the 2-D solver (solver.h:
// continuity from the velocity gradient, momentum with Monaghan's viscosity and Gray,
// Monaghan & Swift's artificial stress, the Jaumann-rate material update of material.h,
// the density floor, free grains, kick-drift-kick leapfrog with the CFL step) with
// 3-vectors and the full stress tensor, and walls that are solids of any shape
// (walls3d.h) with dummy particles whose state is extrapolated as in 2-D (Adami, Hu &
// Adams 2012): velocity mirrored in its normal part, stress the Shepard average with the
// hydrostatic increment on the normal component and the shear in the wall's plane
// mirrored, Coulomb friction capped at μ times the normal wall force.
//
// The work is split into stages that own their state: the neighbour stage (the cell list
// and the per-step neighbour rows with W and ∇W/r), the wall stage (wall_stage.h: dummy
// particles, their extrapolated state, each wall's motion; here also the rows of material
// particles around each dummy), and the core the 2-D solver shares (solver_core.h:
// the particles, the clock, the leapfrog, outlets, the domain check, re-sorting).
// The other parts of the step that depend on the geometry only through the number of
// dimensions (the density floor, the free grains' release, the walls' Coulomb friction
// and the walls' loads, the Verlet candidate rows with their staleness test (verlet.h),
// and of the momentum pair sums Monaghan's viscosity and the artificial-stress factor)
// are one source with the 2-D solver too, templates on the dimension or on the number
// type.
//
// Free grains (fewer than min_neighbours material neighbours in the support) carry no
// stress, take no part in the dummy boundary, and touch a wall as rigid grains of
// diameter Δx (perfectly inelastic normal impact, Coulomb impulse on the slip), as in 2-D.
//
// Moving walls (walls3d.h) carry their dummies along; the dummies' velocity is
// extrapolated about the wall's, the friction opposes the slip relative to it, and the
// hydrostatic increment feels g − a_wall. Solids that overlap are their union: a wall's
// dummy inside an earlier wall's solid at rest (or moving with it) is dropped, and so is
// a moving wall's dummy whose nearest surface point lies on a fixed wall (a fill shoe's
// face on the plate). The safeguard puts back a particle of the bulk found behind a
// surface, as in 2-D.
//
// The material pair sums (velocity gradient, momentum) run in lanes of four over rows
// padded to whole lanes, as in 2-D; the rows keep W and F = (dW/dr)/r per pair and the
// sums form ∇ᵢWᵢⱼ = F (xᵢ − xⱼ) from the positions they read anyway; the velocity
// gradient's material part is summed as each row is built, and the momentum sum reads
// each neighbour's fields as one record of three cache lines.
//
// With the gas phase on (gas.h), the air's Darcy drag acts on every particle as in 2-D,
// from the relative flux of a 3-D grid whose faces the solids close; it is solved every
// `gas.every` steps and held in between.
//
// Determinism: every loop gathers over its neighbours in one fixed order (the cell
// list's, stable in particle index) and writes only its own particle, so results are
// bitwise identical for any number of OpenMP threads, and a restart from a snapshot
// (which keeps the particle order) reproduces the uninterrupted run. The lanes are added
// in one fixed order with no fused multiply-add, so the portable copy and the AVX2 copy
// chosen at load time give the same bits too.
// Threading: a Solver3 is used from one thread; it runs OpenMP loops internally.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "grainflow/sph/cell_list.h"
#include "grainflow/sph/gas.h"
#include "grainflow/sph/kernel.h"
#include "grainflow/sph/material.h"
#include "grainflow/sph/particles.h"
#include "grainflow/sph/solver.h"
#include "grainflow/sph/solver_core.h"
#include "grainflow/sph/verlet.h"
#include "grainflow/sph/wall_stage.h"
#include "grainflow/sph/walls3d.h"

namespace grainflow::sph {

// Rows of neighbours per point with the kernel terms of each pair: index, W and the
// gradient factor F = (dW/dr)/r, so that ∇ᵢWᵢⱼ = F (xᵢ − xⱼ), recomputed from the
// positions where it is summed (20 bytes per pair, not 36 with ∇W stored). Row i starts at
// offset[i] with room for its candidates rounded up to whole lanes of four (it holds a
// subset of them, so it never overflows); it holds count[i] entries, then null entries
// (F = W = 0) up to the next whole lane.
struct PairRows {
  std::vector<std::size_t> offset;
  std::vector<std::uint32_t> count, index;
  std::vector<double> f, w;
  std::size_t begin(std::size_t i) const { return offset[i]; }
  std::size_t end(std::size_t i) const { return offset[i] + count[i]; }
};

namespace detail {

// What Solver3's momentum sum reads of a particle, side by side: 192 bytes, whole cache
// lines, read in blocks of four fields (solver3d.cpp, Records4).
struct alignas(64) PairField3 {
  double x, y, z, vx, vy, vz, rho, c, m;
  double txx, tyy, tzz, txy, txz, tyz;  // σ/ρ²
  double rxx, ryy, rzz, rxy, rxz, ryz;  // R
  double unused[3];
};

}  // namespace detail

class Solver3 : public SolverCore<3> {
 public:
  // A restart passes the snapshot's gas state when the gas phase is on, as in 2-D.
  Solver3(SolverSetup setup, Particles particles, double time = 0.0, std::int64_t step = 0,
          double discharged_mass = 0.0, bool accelerations_valid = false,
          const std::vector<double>* gas_state = nullptr);

  void step();

  double mean_neighbours() const;
  std::size_t bytes_per_particle() const;
  bool in_bulk(std::size_t i) const {
    return count_[i] >= static_cast<std::uint32_t>(setup_.params.min_neighbours);
  }
  std::uint32_t material_neighbours(std::size_t i) const { return count_[i]; }
  // Per wall the force the material exerts on it [N], and the downward force on the
  // wall points facing up (the load on the floors).
  struct WallLoads {
    std::vector<Eigen::Vector3d> force;
    double base = 0.0;
  };
  WallLoads wall_loads() const;
  // The gas phase, or nullptr when it is off.
  const GasPhase3* gas() const { return gas_.get(); }

 private:
  // What 3-D adds to the wall stage: the points of the walls that are there, and the
  // transpose of the particles' wall rows, so that only the dummies some particle reads
  // are extrapolated.
  struct WallRows {
    std::vector<std::uint32_t> active;  // the points of present walls
    std::vector<std::uint32_t> used;    // the points within a bulk particle's support
    PairRows material;                  // per used point, the bulk particles around it
    std::vector<std::uint32_t> slot;    // scratch of the rows' layout, one per point
  };

  void place_walls();
  void enforce_walls();
  void build_candidates();
  void build_neighbours();
  void extrapolate_wall_velocity();
  void extrapolate_wall_stress();
  void update_rates_and_stress(double dt);
  void compute_accelerations(double dt);
  void prepare_pair_fields();
  // The wall neighbours' share of particle i's acceleration: pair terms (each also
  // passed to on_pair(wall point, a)) and Coulomb friction.
  struct WallTerm {
    Eigen::Vector3d a{0.0, 0.0, 0.0}, friction{0.0, 0.0, 0.0};
  };
  template <class OnPair>
  WallTerm wall_term(std::size_t i, double dt, OnPair&& on_pair) const;

  CandidateRows candidates_, wall_candidates_;  // per particle: material and wall points
  PairRows nb_, wall_nb_;             // per particle: material and wall neighbours
  std::vector<std::uint32_t> count_;  // material neighbours within the support
  WallRows wall_rows_;
  // The artificial stress R per particle (xx, yy, zz, xy, xz, yz), and what the momentum
  // sum reads of each particle (prepare_pair_fields).
  std::vector<double> r_[6];
  using PairField = detail::PairField3;
  std::vector<PairField> pair_;
  std::vector<double> volume_;                    // m/ρ at the start of the step
  std::vector<std::array<double, 9>> l_material_;  // Lᵢ from the material rows, row-major
  std::vector<double> rate_;  // dρ/dt of the step, applied after the stress update
  std::unique_ptr<GasPhase3> gas_;
  bool gas_solved_ = false;  // the gas holds a solve (or a restored state)
};

}  // namespace grainflow::sph
