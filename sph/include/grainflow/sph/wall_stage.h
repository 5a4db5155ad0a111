#pragma once
// The wall stage of the SPH solvers, one source for 2-D (polyline walls, walls.h) and 3-D
// (solids, walls3d.h): the dummy particles of every wall (Adami, Hu & Adams 2012), where
// they are, the state extrapolated to them from the material, and per wall its rigid
// motion at the current time and whether it is there (a gate is gone from
// Wall::removed_at on). The solvers fill the extrapolated state; the stage keeps it with
// the points it belongs to, so that the arrays of a dummy cannot come apart.
//
// Threading: used from one thread; the solvers' OpenMP loops read it and each writes only
// its own points' entries.

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "grainflow/sph/kernel.h"
#include "grainflow/sph/walls.h"
#include "grainflow/sph/walls3d.h"

namespace grainflow::sph {

template <int D>
struct WallStage {
  static_assert(D == 2 || D == 3, "the solvers run in two or three dimensions");
  using Vector = Eigen::Matrix<double, D, 1>;
  using Point = std::conditional_t<D == 2, WallPoint, WallPoint3>;
  using WallType = std::conditional_t<D == 2, Wall, Wall3>;
  // The stress components a dummy carries: xx, yy, xy in 2-D (its out-of-plane stress is
  // never read), xx, yy, zz, xy, xz, yz in 3-D.
  static constexpr int kStressComponents = D == 2 ? 3 : 6;

  // The dummies at rest, their positions there and the extrapolated state of a material
  // at rest with density rho0 (no stress, no velocity).
  void assign(std::vector<Point> rest_points, double rho0);
  // The walls' motion and presence at time t: wall_d, wall_v and wall_a of each wall (zero
  // for a fixed one), the points of the moving ones carried along, and `present`. Returns
  // whether the presence changed (a gate opened), and on its first call true: the rows
  // that name wall points must then be rebuilt.
  bool place(const std::vector<WallType>& walls, double time);
  std::size_t size() const { return points.size(); }
  // The references of each dummy's coverage by material, for the fading of its normal
  // stress along the wall (the solvers' extrapolate_wall_stress): cover_full, the kernel
  // sum of a lattice of spacing dx filling the half-space above the wall at the dummy's
  // depth; cover_fixed, the kernel sum of the other dummies on the material side of the
  // dummy's tangent plane (a floor's dummies next to a side wall's), which continue the
  // stress field there as material would. Where a wall moves or a gate opens that
  // neighbourhood changes: the dummies of such a wall and those with one of its dummies
  // within the support do not fade (`fades` 0), as before the fading. Call after
  // assign().
  void compute_coverage(const std::vector<WallType>& walls, const Kernel& kernel, double dx,
                        int layers);
  // The coverage c ∈ [0, 1] of dummy k by material with the kernel sum `sw` and the sum
  // `s_rel` of (ρ/ρ₀) W (the material's sum brought to rest density: sw²/s_rel).
  double coverage(std::size_t k, double sw, double s_rel) const {
    if (!fades[k])
      return 1.0;
    const double c = (sw * sw / s_rel + cover_fixed[k]) / cover_full[k];
    return c < 1.0 ? c : 1.0;
  }

  std::vector<Point> points;                             // rest position, normal, owner
  std::array<std::vector<double>, D> x;                  // current positions
  std::array<std::vector<double>, D> v;                  // extrapolated velocity
  std::array<std::vector<double>, kStressComponents> s;  // extrapolated stress
  std::vector<double> rho;                               // extrapolated density
  std::vector<Vector> wall_d, wall_v, wall_a;   // per wall: displacement from rest, velocity,
                                                // acceleration
  std::vector<std::uint8_t> present;            // per wall: there at the time of place()
  std::vector<double> cover_full, cover_fixed;  // per point: compute_coverage()
  std::vector<std::uint8_t> fades;

 private:
  bool placed_ = false;
};

// Compiled once, in wall_stage.cpp.
extern template struct WallStage<2>;
extern template struct WallStage<3>;

}  // namespace grainflow::sph
