#pragma once
// Rigid walls and outlets of 3-D runs (y is up, as in 2-D).
//
// A wall is a solid described by its signed distance: positive on the material side,
// negative inside the solid. Its dummy particles (the same boundary as in 2-D, walls.h
// and solver.h: Adami, Hu & Adams 2012) are the points of the particle lattice — spacing
// Δx, offset Δx/2 from the origin, the lattice the material blocks are filled on —
// inside the solid within `layers`·Δx of its surface, each with the unit normal of the
// surface towards the material and a corner flag where the nearest surface point is on
// an edge (a box's), where the normal is not defined. Shapes:
//   plane     the half-space behind a plane through `point` with `normal` towards the
//             material (a floor, an incline, a back wall); bounded by the domain;
//   box       the material inside the box [min, max], the solid around it (a die cavity,
//             a container; a top above the domain leaves it open), or with
//             material_inside false a solid block with the material around it (a plate,
//             a wall of a fill shoe, a silo floor beside its slot);
//   cylinder  a tube about the vertical axis through (centre_x, centre_z) of `radius`,
//             between y_min and y_max, the material inside (the tube of a column
//             collapse, a silo) or outside (a post);
//   cone      a hopper: the material inside a cone about the vertical axis whose radius
//             is `radius` at y_min and grows with `half_angle` up to y_max;
//   mesh      a closed triangle mesh (an STL file: mesh.h), the solid inside its surface
//             and the material outside (a punch, an obstacle), or with material_inside
//             the material inside and the solid around it (a die or container given as
//             its cavity's surface); its sharp edges and corners (faces more than 10°
//             apart) are edges, those between coplanar triangles are not.
//
// A wall may move rigidly on a prescribed path (the fill shoe of a die filling): its
// dummies move with it, their velocity is extrapolated about the wall's and the
// hydrostatic increment feels g − a_wall, as in 2-D.
//
// An outlet is a box; particles entering it are removed and counted as discharged.
//
// Threading: value types and pure functions.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "grainflow/sph/mesh.h"
#include "grainflow/sph/walls.h"

namespace grainflow::sph {

struct Wall3 {
  enum class Shape { plane, box, cylinder, cone, mesh };
  std::string name;
  Shape shape = Shape::plane;
  Eigen::Vector3d point{0.0, 0.0, 0.0};   // plane
  Eigen::Vector3d normal{0.0, 1.0, 0.0};  // plane: unit, towards the material
  Eigen::Vector3d min{0.0, 0.0, 0.0};     // box
  Eigen::Vector3d max{0.0, 0.0, 0.0};     // box
  double centre_x = 0.0, centre_z = 0.0;  // cylinder, cone: the vertical axis
  double radius = 0.0;                    // cylinder; cone: at y_min
  double y_min = 0.0, y_max = 0.0;        // cylinder, cone
  double half_angle_deg = 30.0;           // cone, from the vertical
  bool material_inside = true;            // cylinder, box, mesh (false: a solid mesh)
  std::shared_ptr<const MeshSurface> mesh;  // mesh: shared, so that copies are cheap
  double friction = 0.6;                  // Coulomb coefficient μ
  // A gate: from this time on the wall is gone [s].
  double removed_at = std::numeric_limits<double>::infinity();
  // A rigid translation by trapezoidal passes (walls.h), as 2-D walls move; the shape
  // above is its rest position. No passes: fixed.
  WallMotion3 motion;
};

struct Outlet3 {
  Eigen::Vector3d min{0.0, 0.0, 0.0}, max{0.0, 0.0, 0.0};
};

// The signed distance of p from the wall's surface (positive on the material side) and
// the unit normal of the nearest surface point, towards the material. `edge` is set
// where that point lies on an edge or a corner of the surface.
struct SurfaceDistance {
  double distance = 0.0;
  Eigen::Vector3d normal{0.0, 1.0, 0.0};
  bool edge = false;
};
SurfaceDistance surface_distance(const Wall3& wall, const Eigen::Vector3d& p);
// The same where the surface is nearer than `within`; where it is not, a distance of
// +∞ or the exact one (a mesh's search stops at `within`, the analytic shapes are exact).
SurfaceDistance surface_distance(const Wall3& wall, const Eigen::Vector3d& p, double within);

struct Box3 {
  Eigen::Vector3d min{-1.0, -1.0, -1.0}, max{1.0, 1.0, 1.0};
};

struct WallPoint3 {
  double x = 0.0, y = 0.0, z = 0.0;
  double nx = 0.0, ny = 1.0, nz = 0.0;
  int wall = 0;
  bool corner = false;
};

// The dummy particles of `wall` within `box` (the domain): lattice points inside the
// solid within layers·dx of the surface.
std::vector<WallPoint3> make_wall_points(const Wall3& wall, int wall_index, double dx, int layers,
                                         const Box3& box);

// The surface of `wall` at rest within the domain `box` as triangles, for viewers: a
// plane's polygon where it cuts the box, a box's faces, a cylinder's or a cone's mantle
// in `segments` facets around the axis, a mesh's triangles that reach into the box.
struct TriangleSurface {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;
};
TriangleSurface wall_surface(const Wall3& wall, const Box3& box, int segments = 48);

// Where the surface of `wall`, displaced by `d` from its rest position, meets the plane
// z = z0, as polylines in (x, y) within the rectangle of the domain `box` (a camera that
// looks along z through a glass wall sees the walls so). A plane parallel to z = z0 (the
// glass itself) and a wall the plane misses have no trace; a cone's curves are sampled
// at `samples` heights; a mesh's trace is a segment per triangle the plane crosses.
std::vector<std::vector<Eigen::Vector2d>> section_traces(const Wall3& wall,
                                                         const Eigen::Vector3d& d, double z0,
                                                         const Box3& box, int samples = 64);

}  // namespace grainflow::sph
