#pragma once
// Closed triangle meshes (STL files) as solids of 3-D walls (walls3d.h): the file's
// reader, the check that a mesh encloses a volume, and its signed distance.
//
// The signed distance of a point is the distance to the nearest point of any triangle
// (closest point on a triangle: Ericson, Real-Time Collision Detection, 2005, §5.1.5),
// positive outside the closed surface; its sign is that of the angle-weighted
// pseudo-normal of the nearest feature — face, edge or vertex — against the vector from
// the nearest point to the point (Bærentzen & Aanæs 2005, IEEE TVCG 11:243), which is
// right for every point, near or far, of a closed, consistently oriented mesh. A bounding
// volume hierarchy over the triangles, searched nearest box first with the best
// distance so far as the bound, keeps a query to the few triangles near its answer.
//
// Threading: value types; a MeshSurface is immutable after construction and may be
// queried from any number of threads.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace grainflow::sph {

// Vertices, and triangles as indices into them, each counter-clockwise seen from the
// side its normal points to (STL's right-hand rule: outward for a solid).
struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;
};

// Reads an ASCII or binary STL file; vertices repeated per facet are welded where their
// coordinates are equal. Throws std::runtime_error naming the file and the problem: not an
// STL, a binary file shorter or longer than its triangle count says, an ASCII syntax
// error (with the line), a non-finite coordinate, no triangle.
TriangleMesh read_stl(const std::filesystem::path& path);

// What keeps a mesh from enclosing a volume: edges that belong to one triangle only
// (open), to more than two (non-manifold), or to two that run along it the same way
// (inconsistently oriented), and triangles with two equal vertices or no area.
struct MeshDefects {
  std::size_t open_edges = 0, nonmanifold_edges = 0, misoriented_edges = 0;
  std::size_t degenerate_triangles = 0;
  Eigen::Vector3d example{0.0, 0.0, 0.0};  // the midpoint of the first defect found
  bool closed() const {
    return open_edges + nonmanifold_edges + misoriented_edges + degenerate_triangles == 0;
  }
  // "3 open edges, 1 non-manifold edge (e.g. at (0.1, 0, 0.2))"; empty when closed.
  std::string describe() const;
};
MeshDefects find_defects(const TriangleMesh& mesh);

// The signed distance of a point from a mesh's surface: positive outside, the unit
// normal of the surface at the nearest point pointing outward (the direction from it to
// the point, or on the surface the pseudo-normal), and whether the nearest point is on a
// sharp edge or corner (adjacent faces more than 10° apart) where the normal is not
// defined. Edges between coplanar triangles of one flat face are not sharp.
struct MeshDistance {
  double distance = 0.0;
  Eigen::Vector3d normal{0.0, 1.0, 0.0};
  bool sharp = false;
};

// A closed mesh prepared for signed-distance queries.
class MeshSurface {
 public:
  // Throws std::runtime_error with find_defects' description if the mesh is not closed, or
  // if it encloses no volume. A mesh turned inside out (negative signed volume) is
  // flipped.
  explicit MeshSurface(TriangleMesh mesh);

  MeshDistance distance(const Eigen::Vector3d& p) const;
  // The same where the surface is nearer than `within`; farther, the distance is +∞ on
  // either side (the search stops at `within`: the solver's per-step contact test needs
  // only the surface within the kernel support).
  MeshDistance distance(const Eigen::Vector3d& p, double within) const;

  const TriangleMesh& mesh() const { return mesh_; }  // oriented outward
  bool flipped() const { return flipped_; }           // whether the input was inside out
  double volume() const { return volume_; }
  const Eigen::Vector3d& min() const { return min_; }  // the bounding box
  const Eigen::Vector3d& max() const { return max_; }

  // The triangles, in the hierarchy's order, and the normals and adjacency of their
  // features (mesh.cpp).
  struct Triangle {
    Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = a, c = a, normal = a;
    std::array<std::uint32_t, 3> vertex{};  // a, b, c
    std::array<std::uint32_t, 3> edge{};    // ab, bc, ca
  };
  struct Edge {
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();         // the lower-numbered vertex
    Eigen::Vector3d direction = Eigen::Vector3d::Zero();      // to the other, unit
    Eigen::Vector3d pseudo_normal = Eigen::Vector3d::Zero();  // the sum of the face normals
    bool coplanar = false, sharp = false;
  };
  struct Vertex {
    Eigen::Vector3d pseudo_normal = Eigen::Vector3d::Zero();  // angle-weighted sum of theirs
    bool coplanar = false, sharp = false;
  };
  struct Node {
    Eigen::Vector3d min = Eigen::Vector3d::Zero(), max = Eigen::Vector3d::Zero();
    std::uint32_t first = 0, count = 0;  // a leaf's triangles; an inner node: count 0,
                                         // children first and first + 1
  };

 private:
  TriangleMesh mesh_;
  bool flipped_ = false;
  double volume_ = 0.0;
  Eigen::Vector3d min_ = Eigen::Vector3d::Zero(), max_ = Eigen::Vector3d::Zero();
  std::vector<Triangle> triangles_;
  std::vector<Edge> edges_;
  std::vector<Vertex> vertices_;
  std::vector<Node> nodes_;
};

}  // namespace grainflow::sph
