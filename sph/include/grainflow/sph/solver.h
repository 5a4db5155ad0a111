#pragma once
// The SPH solver for 2-D granular flow, plane strain or axisymmetric (Bui, Fukagawa,
// Sako & Ohno 2008; Monaghan 2005 for the particle method in general). Per particle i, with
// ∇ᵢWᵢⱼ = xᵢⱼ/rᵢⱼ ∂W/∂r (thesis eq. 4.14):
//   continuity     dρᵢ/dt = −ρᵢ tr Lᵢ = ρᵢ Σⱼ Vⱼ (vᵢ − vⱼ)·∇ᵢWᵢⱼ (wall particles included)
//   momentum       dvᵢ/dt = Σⱼ mⱼ (σᵢ/ρᵢ² + σⱼ/ρⱼ² + (Rᵢ + Rⱼ) fᵢⱼⁿ − Πᵢⱼ I)·∇ᵢWᵢⱼ + g
//   velocity grad. ∂v_α/∂x_β|ᵢ = Σⱼ (mⱼ/ρⱼ)(vⱼ − vᵢ)_α ∂ᵢWᵢⱼ/∂x_β
// with Monaghan's artificial viscosity Πᵢⱼ = (−α c̄ μᵢⱼ + β μᵢⱼ²)/ρ̄ᵢⱼ for approaching
// pairs, μᵢⱼ = h vᵢⱼ·xᵢⱼ/(rᵢⱼ² + 0.01h²), and the artificial stress of Gray, Monaghan &
// Swift (2001): R = −ε σ'/ρ² on the tensile principal components, fᵢⱼ = W(r)/W(Δx),
// n = 4. Stress follows the Jaumann rate and the material model (material.h).
// When on, the air's Darcy drag (gas.h) and the friction of the rig's front and back
// faces (SideFaces) add to the momentum equation.
// Time integration: kick-drift-kick leapfrog with Δt = C h/(c + |v|ₘₐₓ).
// The parts of the step that depend on the geometry only through the number of
// dimensions are one source with the 3-D solver (solver3d.h): the state and step parts
// of SolverCore<D> (solver_core.h: the leapfrog, the CFL step, outlets, the domain check,
// re-sorting, total mass and kinetic energy), the wall stage (wall_stage.h), the Verlet
// candidate rows with their staleness test (verlet.h), and as templates on the dimension
// or on the number type the density floor, the free grains' release, the walls' Coulomb
// friction and the loads it and the dummies put on each wall, and of the momentum pair sums Monaghan's viscosity and the artificial-stress
// factor.
//
// Density floor: ρ ≥ f ρ₀ (solver.min_density, f = 0.8). Where a particle's neighbours
// move apart (a grain leaving the free surface of a falling stream) −ρ tr L lowers its
// density without bound, yet a grain that separates from the others is not material
// growing looser than its loosest packing. Unbounded, such particles reached 0.1 ρ₀, and
// with volumes mⱼ/ρⱼ ten times their own they dominated their neighbours' velocity
// gradients when they landed: in paper B's die filling that made a 280 kPa pressure
// spot on the plate (100 times the overburden) and the run blew up.
//
// Walls (walls.h): dummy particles with the material's state extrapolated to them
// (Adami, Hu & Adams 2012): the stress with its normal component corrected for the
// hydrostatic gradient and its shear mirrored, the velocity with its tangential part
// kept and its normal part mirrored about the wall's (free slip, no penetration).
// Tangential friction is a Coulomb force opposing the slip, capped at μ times the
// normal wall force.
//
// Free grains: a particle with fewer than `min_neighbours` material neighbours within
// its support (a grain thrown off the bulk, the tip of a thin spray) has no
// neighbourhood to define a stress or a strain rate on. It carries no stress (its
// stress is zeroed, its density held) and moves ballistically under gravity and the
// pair forces of any bulk neighbours. It does not take part in the wall's SPH boundary
// (neither pushed by the dummy particles nor averaged into them); instead it touches a
// wall as a rigid grain of diameter Δx: arriving within Δx/2 of the surface, its
// velocity into the wall is removed (a perfectly inelastic impact) and its slip reduced
// by μ times the removed normal velocity (a Coulomb impulse), so a grain resting on a
// floor slides with the deceleration μ g cos θ and stops. Without this, a grain that
// left the bulk kept its overburden stress (−1.8 kPa) and bounced on the floor at up to
// 0.27 m/s to the end of a column collapse (docs/sph.md, "Free grains").
//
// Axisymmetry (SolverParams::geometry): x is the radius r ≥ 0, y the axis z, and the
// out-of-plane stress zz the hoop stress σ_θθ. Multiplied by r, the momentum balance in
// cylindrical coordinates is a planar divergence of starred fields plus one hoop term
// (Petschek & Libersky 1993, J. Comput. Phys. 109:76):
//   ρ* dv/dt = ∇·σ* − σ_θθ e_r + ρ* g,  σ* = r σ (in-plane components), ρ* = r ρ,
// so the momentum sum above runs on m* = M/(2π) (M the particle's ring mass, constant),
// ρ* and σ*/ρ*² = σ/(ρ² r), and its pair terms keep their symmetry, with which the work of
// the stress matches the energy the stress update stores (a form that put the terms
// (σ_rr − σ_θθ)/r and σ_rz/r beside planar sums was unstable next to the axis: a
// cylinder of sand at rest blew up within 0.05 s). The velocity gradient is the planar
// one with the half-plane areas m*/ρ*, and
//   continuity     dρᵢ/dt = −ρᵢ (tr Lᵢ + v_r,ᵢ/rᵢ)
//   hoop rate      ε̇_θθ = v_r/r (no spin), into the material's stress update.
// The axis is a frictionless wall at r = 0: its dummies mirror v_r and σ_rz (the
// symmetry condition), and their starred mass m_w r_w is taken with their signed r_w, so
// the starred fields continue oddly across the axis as r does. Viscosity and artificial
// stress act with the planar masses. r of a particle is at least Δx/4, the closest the
// wall lets it come. The ring masses sum to the body's mass [kg]; forces and energies
// are the whole body's [N, J].
//
// Determinism: all loops gather over neighbours in a fixed order and write only their
// own particle, so results are bitwise identical for any number of OpenMP threads. The
// material pair sums run in lanes of four with one fixed order of adding the lanes, so
// the portable copy and the AVX2 copy chosen at load time give the same bits too.
// Threading: a Solver is used from one thread; it runs OpenMP loops internally.

#include <cstdint>
#include <memory>
#include <vector>

#include "grainflow/sph/cell_list.h"
#include "grainflow/sph/gas.h"
#include "grainflow/sph/kernel.h"
#include "grainflow/sph/material.h"
#include "grainflow/sph/particles.h"
#include "grainflow/sph/solver_core.h"
#include "grainflow/sph/verlet.h"
#include "grainflow/sph/wall_stage.h"
#include "grainflow/sph/walls.h"
#include "grainflow/sph/walls3d.h"

namespace grainflow::sph {

class Solver : public SolverCore<2> {
 public:
  // Computes the initial accelerations unless `accelerations_valid` (a restart, which
  // passes the snapshot's gas state when the gas phase is on).
  Solver(SolverSetup setup, Particles particles, double time = 0.0, std::int64_t step = 0,
         double discharged_mass = 0.0, bool accelerations_valid = false,
         const std::vector<double>* gas_state = nullptr);

  // One kick-drift-kick step. Throws std::runtime_error when a particle leaves the
  // domain or a state becomes non-finite.
  void step();

  // Mean number of material neighbours per particle in the last step.
  double mean_neighbours() const;
  // Bytes per particle of the solver's state and work arrays (not counting walls).
  std::size_t bytes_per_particle() const;
  // The gas phase, or nullptr when it is off.
  const GasPhase* gas() const { return gas_.get(); }
  // Whether particle i carries stress: it has at least min_neighbours material
  // neighbours within the support (as of the last step).
  bool in_bulk(std::size_t i) const {
    return nb_.count[i] >= static_cast<std::uint32_t>(setup_.params.min_neighbours);
  }
  // Material neighbours of particle i within the support (as of the last step).
  std::uint32_t material_neighbours(std::size_t i) const { return nb_.count[i]; }
  // Per wall, the force the material exerts on it in the last step (the reaction of its
  // dummy particles' pair forces and of its Coulomb friction, free grains' impulses not
  // included) [N per metre of depth]; and the downward force on the wall points facing
  // up (normal within 45° of +y): the load on the floors.
  struct WallLoads {
    std::vector<Eigen::Vector2d> force;
    double base = 0.0;
  };
  WallLoads wall_loads() const;
  // Current wall particle positions.
  const std::vector<double>& wall_x() const { return walls_.x[0]; }
  const std::vector<double>& wall_y() const { return walls_.x[1]; }

 private:
  void place_walls();
  void enforce_walls();
  void build_candidate_lists();
  void build_neighbour_lists();
  std::uint64_t walls_ended_at(double x, double y) const;
  std::size_t drop_ended_walls(std::uint64_t ends, std::size_t base, std::size_t count);
  void update_rates_and_stress(double dt);
  void extrapolate_wall_velocity();
  void extrapolate_wall_stress();
  void compute_accelerations(double dt);
  void prepare_pair_fields();
  bool axisymmetric() const { return setup_.params.geometry == Geometry::axisymmetric; }
  // Axisymmetry: the gradient g = {∂fx/∂x, ∂fx/∂y, ∂fy/∂x, ∂fy/∂y} of a field at particle i
  // in the form whose work matches the momentum sum, (1/ρ*ᵢ) Σⱼ m*ⱼ (fⱼ − fᵢ) ⊗ ∇ᵢWᵢⱼ over
  // the material and wall neighbours (wfx, wfy the field at the wall points; a dummy's m*
  // is ρ_w r_w Δx²). Of the velocity it is L; of the position x it is ∇r.
  void ring_gradient(std::size_t i, const double* fx, const double* fy, const double* wfx,
                     const double* wfy, double g[4]) const;
  // The radius of the hoop terms: x, at least Δx/4.
  double hoop_radius(std::size_t i) const {
    return std::max(p_.x[i], 0.25 * setup_.params.spacing);
  }
  // The wall neighbours' share of particle i's acceleration: their pair terms, each also
  // passed to on_pair(wall point, ax, ay), and the Coulomb friction (friction_x/y).
  struct WallTerm {
    double ax = 0.0, ay = 0.0, friction_x = 0.0, friction_y = 0.0, weight = 0.0;
  };
  template <class OnPair>
  WallTerm wall_term(std::size_t i, double dt, OnPair&& on_pair) const;
  void free_grain_contact(std::size_t i, std::size_t w, const PolylineProximity& pr, double radius);
  void release_free_grain(std::size_t i);

  double wall_reach_ = 0.0;  // support + dummy layer thickness
  std::vector<std::size_t> walls_cut_at_ends_;  // the walls that do not act beyond their ends
  // Per particle, bit w: beyond an end of wall w, which it then does not interact with
  // (set only where wall points are within the support).
  std::vector<std::uint64_t> beyond_wall_end_;

  std::vector<double> rxx_, ryy_, rxy_;  // artificial stress per particle
  std::vector<double> txx_, tyy_, txy_;  // σ/ρ² per particle
  std::vector<double> volume_;           // m/ρ per particle
  // Axisymmetry only: the starred fields of the material pair sums, ρ* = ρ r and R/r, per
  // particle (σ/(ρ² r) goes into txx_, tyy_, txy_; the sums run on the ring masses
  // M = 2π m* and are scaled by 1/(2π)), and the ∇r of the hoop rate, which the hoop
  // term of the same step reads (gradient_fresh).
  struct RingFields {
    std::vector<double> rho, rxx, ryy, rxy, grad_rx, grad_rz;
    bool gradient_fresh = false;
  };
  RingFields ring_;
  std::vector<double> particle_sound_speed_;
  CellList wall_cells_;

  // Verlet candidate rows (verlet.h): per particle the other particles and the wall
  // points of the walls there, per wall point the particles (where everything was when
  // they were built is the core's candidates_origin_).
  CandidateRows candidates_, wall_candidates_, wall_point_candidates_;

  // Neighbour lists of the current step: index, kernel gradient ∇ᵢWᵢⱼ and W. Built once
  // per step from the candidates, read by both pair loops. Particle i's row starts at
  // offset[i] and holds its candidate count rounded up to whole lanes: the neighbours
  // are a subset of the candidates, so a row can never overflow.
  struct NeighbourList {
    std::vector<std::size_t> offset;  // n + 1 entries
    std::vector<std::uint32_t> count, index;
    std::vector<double> gx, gy, w;
    // Rows sized for the candidate rows of n particles.
    void lay_out(const CandidateRows& candidates, std::size_t n);
  };
  NeighbourList nb_, wall_nb_;
  std::unique_ptr<GasPhase> gas_;
  bool gas_solved_ = false;  // the gas holds a solve (or a restored state)
};

}  // namespace grainflow::sph
