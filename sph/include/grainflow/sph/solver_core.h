#pragma once
// What the SPH solvers of the three geometries share: their setup (the parameters, the
// materials, the walls, the domain), and SolverCore<D>, the state and the parts of a step
// that every geometry of D dimensions runs the same way: the particles, the time and step
// count, the kernel, the per-material constants of the material models (the yield cone,
// the sound speed, the density floor), the wall stage (wall_stage.h), the record of where
// the Verlet candidate rows were built (verlet.h), and the kick-drift-kick leapfrog with
// the CFL step, the domain check and the conserved totals. Solver (2-D, plane strain and
// axisymmetric, solver.h) and Solver3 (3-D, solver3d.h) add the stages that differ: the
// neighbour rows, the walls' extrapolation and pair terms, and the geometry's own terms
// (the hoop terms of axisymmetry, the gas phase and the side faces of plane strain).
//
// Threading: used from one thread; the solvers run OpenMP loops internally.

#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "grainflow/sph/cell_list.h"
#include "grainflow/sph/gas.h"
#include "grainflow/sph/kernel.h"
#include "grainflow/sph/material.h"
#include "grainflow/sph/particles.h"
#include "grainflow/sph/verlet.h"
#include "grainflow/sph/wall_stage.h"
#include "grainflow/sph/walls.h"
#include "grainflow/sph/walls3d.h"

namespace grainflow::sph {

// plane_strain and axisymmetric run on Solver (solver.h), three_d on Solver3 (solver3d.h).
enum class Geometry { plane_strain, axisymmetric, three_d };

struct SolverParams {
  Geometry geometry = Geometry::plane_strain;
  KernelType kernel = KernelType::cubic_spline;
  double spacing = 0.0025;  // initial particle spacing Δx [m]
  double h_factor = 1.2;    // smoothing length h = h_factor Δx
  double cfl = 0.2;         // C in Δt = C h / (c + |v|max)
  double fixed_dt = 0.0;    // > 0: constant time step instead of the CFL one [s]
  double viscosity_alpha = 0.1;
  double viscosity_beta = 0.0;
  double artificial_stress = 0.3;             // ε of Gray et al. (2001); 0 switches it off
  double gravity_x = 0.0, gravity_y = -9.81;  // [m/s²]
  double gravity_z = 0.0;                     // [m/s²], 3-D only
  double damping = 0.0;                       // velocity damping for preparing states at rest [1/s]
  int resort_every = 20;                      // steps between re-sorting the particles by cell
  double neighbour_skin = 0.5;                // Verlet skin over Δx (0: search every step)
  double min_density_ratio = 0.8;             // density floor over the material's ρ₀
  // Fewest material neighbours within the kernel support for a particle to carry stress
  // (see "Free grains" above; 0: every particle does).
  int min_neighbours = 5;
};

// Particles leaving this box end the run with an error (they escaped every wall).
struct Domain {
  double x_min = -1.0, x_max = 1.0, y_min = -1.0, y_max = 1.0;
  double z_min = -1.0, z_max = 1.0;  // 3-D only
};

// The front and back faces of a rig of finite depth (paper A's is 20 mm deep between
// Plexiglas plates): in plane strain they hold ε_zz = 0, so σ_zz is the normal stress
// on them, and each resists the slip past it with Coulomb friction μ |σ_zz| per unit
// area. Over the depth D that is a deceleration of at most 2 μ |σ_zz| / (ρ D) (the
// side-wall friction of quasi-2-D granular flows: Jop, Forterre & Pouliquen 2005;
// Taberlet et al. 2003). Inside the box of `moving_wall` (the fill shoe) the faces are
// that wall's and move with it; elsewhere they are fixed.
struct SideFaces {
  double depth = 0.0;     // D [m]; 0: no faces (pure plane strain)
  double friction = 0.0;  // μ of the material on the faces
  int moving_wall = -1;   // the wall whose bounding box carries its own faces (-1: none)
};

struct SolverSetup {
  SolverParams params;
  std::vector<Material> materials;  // already stiffness-scaled
  std::vector<Wall> walls;
  std::vector<Outlet> outlets;
  Domain domain;
  GasParams gas;  // the air in the pores (gas.h); off unless enabled
  SideFaces side_faces;
  // 3-D runs (Geometry::three_d) have these instead of walls and outlets.
  std::vector<Wall3> walls_3d;
  std::vector<Outlet3> outlets_3d;
};

template <int D>
class SolverCore {
 public:
  static_assert(D == 2 || D == 3, "the solvers run in two or three dimensions");

  double time() const { return time_; }
  std::int64_t step_count() const { return step_; }
  double last_dt() const { return last_dt_; }
  // The CFL time step for the current state.
  double stable_dt() const;
  const Particles& particles() const { return p_; }
  const SolverSetup& setup() const { return setup_; }
  const Kernel& kernel() const { return kernel_; }
  double discharged_mass() const { return discharged_mass_; }
  double total_mass() const;
  double kinetic_energy() const;
  // Particles the no-penetration safeguard had to put back (should stay near zero).
  std::int64_t wall_corrections() const { return wall_corrections_; }
  std::size_t wall_particle_count() const { return walls_.size(); }
  // Whether wall w is there at the current time (a gate is removed at its removed_at).
  bool wall_present(std::size_t w) const { return time_ < walls()[w].removed_at; }

 protected:
  // The kernel of D dimensions and the materials' constants for `setup`.
  SolverCore(SolverSetup setup, Particles particles, double time, std::int64_t step,
             double discharged_mass);

  // The walls of the setup: its polylines in 2-D, its solids in 3-D.
  const std::vector<typename WallStage<D>::WallType>& walls() const;
  // The first half of a step: Δt (fixed or CFL), the half kick and the drift of the
  // leapfrog, the clock advanced. Returns Δt.
  double begin_step();
  // The closing half kick with the new accelerations.
  void end_step(double dt);
  // The Δt of the last accelerations, or the CFL step before any (the walls' friction
  // caps, which wall_loads() evaluates again).
  double forces_dt() const { return force_dt_ > 0.0 ? force_dt_ : stable_dt(); }
  // Whether this step re-sorts the particles by cell (solver.resort_every).
  bool resort_due() const;
  // Whether the candidate rows may have missed a pair (verlet.h).
  bool candidates_stale() const;
  // Throws when a particle left the domain or a state is not finite.
  void check_domain() const;
  // Removes the particles in an outlet, their mass counted as discharged; returns whether
  // there were any (the rows that name particles are then stale).
  bool discharge_outlets();
  // Re-sorts the particles by cell, so that neighbours are close in memory.
  void sort_particles();

  SolverSetup setup_;
  Kernel kernel_;
  Particles p_;
  double time_ = 0.0, last_dt_ = 0.0, discharged_mass_ = 0.0;
  double force_dt_ = 0.0;  // the Δt the last accelerations were computed with
  std::int64_t step_ = 0, wall_corrections_ = 0;
  double w_dx_ = 1.0;  // W(Δx), for the artificial-stress factor f = W(r)/W(Δx)

  std::vector<DruckerPragerCoefficients> dp_;  // per material (unused for Krieg)
  std::vector<double> sound_speed_;            // per material
  std::vector<double> min_density_;            // per material, the density floor
  std::vector<double> inv_rest_density_;       // per material, 1/ρ₀

  // The particles' cell list, of the last sort or candidate search.
  std::conditional_t<D == 2, CellList, CellList3> cells_;
  WallStage<D> walls_;  // dummy particles, their extrapolated state, the walls' motion
  // Where the particles and walls were when the candidate rows were built.
  CandidateOrigin<D> candidates_origin_;
};

// Compiled once, in solver_core.cpp.
extern template class SolverCore<2>;
extern template class SolverCore<3>;

}  // namespace grainflow::sph
