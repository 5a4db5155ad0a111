#pragma once
// Rigid walls and outlets.
//
// A wall is an open polyline; the material lies on its left (the side the left normal
// (−t_y, t_x) of each segment points to). It is represented in the solver by layers of
// fixed "dummy" particles on the other side, generated on a lattice of the particle
// spacing, whose stress is extrapolated from the material each step (Adami, Hu & Adams
// 2012, generalised to the stress tensor; see docs/sph.md). A wall may move rigidly on
// a prescribed path made of trapezoidal-velocity passes (accelerate, constant speed,
// decelerate), which is how the fill shoe travels forward and back.
//
// An outlet is a box below which particles leave the model; their mass is counted as
// discharged.
//
// Threading: value types and pure functions.

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

namespace grainflow::sph {

// Moves `distance` (signed, along the motion's direction) starting at start_time:
// constant acceleration up to `speed`, constant speed, constant deceleration to rest.
// When the distance is too short to reach `speed` the profile is triangular.
struct MotionPass {
  double start_time = 0.0;    // [s]
  double distance = 0.0;      // [m], signed
  double speed = 0.1;         // [m/s], > 0
  double acceleration = 5.0;  // [m/s²], > 0
  bool operator==(const MotionPass&) const = default;
};

// A rigid translation along a fixed direction by passes; 2-D walls move in the plane,
// 3-D walls (walls3d.h) in space.
template <class Vector>
struct BasicWallMotion {
  Vector direction = Vector::UnitX();  // unit vector
  std::vector<MotionPass> passes;
  bool moves() const { return !passes.empty(); }
  bool operator==(const BasicWallMotion&) const = default;
};
using WallMotion = BasicWallMotion<Eigen::Vector2d>;
using WallMotion3 = BasicWallMotion<Eigen::Vector3d>;

// Duration of one pass.
double pass_duration(const MotionPass& pass);
// The signed distance travelled along the direction by time t, and its first and second
// time derivatives: the sums over the passes.
double motion_travel(const std::vector<MotionPass>& passes, double t);
double motion_speed(const std::vector<MotionPass>& passes, double t);
double motion_acceleration(const std::vector<MotionPass>& passes, double t);

template <class Vector>
Vector wall_displacement(const BasicWallMotion<Vector>& motion, double t) {
  return motion_travel(motion.passes, t) * motion.direction;
}
template <class Vector>
Vector wall_velocity(const BasicWallMotion<Vector>& motion, double t) {
  return motion_speed(motion.passes, t) * motion.direction;
}
template <class Vector>
Vector wall_acceleration(const BasicWallMotion<Vector>& motion, double t) {
  return motion_acceleration(motion.passes, t) * motion.direction;
}

struct Wall {
  std::string name;
  std::vector<Eigen::Vector2d> points;  // at least two, in its rest position [m]
  double friction = 0.6;                // Coulomb coefficient μ
  WallMotion motion;                    // no passes: fixed
  // false for a wall whose ends rest on another surface (the fill shoe on the base
  // plate): material beyond either end of its polyline is on the far side of that
  // surface and neither feels this wall nor enters its dummies' extrapolation. true for
  // a wall whose ends are edges of a solid body (a silo floor at its slot).
  bool acts_beyond_ends = true;
  // A gate: from this time on the wall is gone (it opens at once) [s].
  double removed_at = std::numeric_limits<double>::infinity();
};

// Particles entering x_min < x < x_max, y < y_max are removed and counted as discharged.
struct Outlet {
  double x_min = 0.0, x_max = 0.0, y_max = 0.0;
};

// The nearest point of a polyline to a point.
struct PolylineProximity {
  double distance = 0.0;
  Eigen::Vector2d closest{0.0, 0.0};
  Eigen::Vector2d normal{0.0, 0.0};  // unit, towards the material side
  bool material_side = true;         // the point lies on the material side
  bool covered = false;              // the nearest point is not an end of the polyline
  bool vertex = false;               // the nearest point is an interior vertex
};

PolylineProximity polyline_proximity(const std::vector<Eigen::Vector2d>& points,
                                     const Eigen::Vector2d& p);

// One dummy particle: rest position, unit normal towards the material, owning wall,
// and whether it lies in the corner region of a vertex (nearest to the vertex itself).
struct WallPoint {
  double x = 0.0, y = 0.0;
  double nx = 0.0, ny = 0.0;
  int wall = 0;
  bool corner = false;
};

// Lattice points of spacing dx (offset dx/2 from the first vertex) behind the wall, up
// to layers·dx from it, and not beyond its ends.
std::vector<WallPoint> make_wall_points(const Wall& wall, int wall_index, double dx, int layers);

}  // namespace grainflow::sph
