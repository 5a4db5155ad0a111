// Triangle-mesh walls (mesh.h, walls3d.h): STL files read alike in ASCII and binary; bad
// files refused with the reason; open meshes refused with the count of open edges; an
// inside-out mesh flipped; the signed distance of a cube mesh equal to the box shape's
// to round-off, with the edge flag on the cube's edges only; the hierarchy's answer equal
// to a search of every triangle; a 3-D run in a box given as a mesh, and on a floor given
// as a slab, bit for bit the run with the built-in shapes.
#include <omp.h>

#include <algorithm>
#include <bit>
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <string>

#include <Eigen/Geometry>

#include "grainflow/sph/mesh.h"
#include "grainflow/sph/solver3d.h"
#include "grainflow/sph/walls3d.h"
#include "scenes.h"

using namespace grainflow::sph;
namespace fs = std::filesystem;

namespace {

// A folder of its own under the system's temporary one, removed at the end of the test.
struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& name) {
    path = fs::temp_directory_path() /
           (name + "-" + std::to_string(std::random_device{}()) + "-" +
            std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ignored;
    fs::remove_all(path, ignored);
  }
};

// The box [lo, hi] as triangles facing outward, each face an n × n grid of squares cut
// along a diagonal (n = 1: the 12 triangles of a cube).
TriangleMesh box_mesh(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, int n = 1) {
  TriangleMesh m;
  auto vertex = [&](const Eigen::Vector3d& p) {
    m.vertices.push_back(p);
    return static_cast<std::uint32_t>(m.vertices.size() - 1);
  };
  // Each face: axis a normal to it, at lo (sign −1) or hi (+1); u, v the other two axes
  // in the order that makes u × v point along the outward normal.
  for (int a = 0; a < 3; ++a)
    for (int side : {-1, 1}) {
      int u = (a + 1) % 3, v = (a + 2) % 3;
      if (side < 0)
        std::swap(u, v);
      std::vector<std::uint32_t> grid;
      for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) {
          Eigen::Vector3d p;
          p[a] = side < 0 ? lo[a] : hi[a];
          // The grid's end points exactly at lo and hi.
          p[u] = i == n ? hi[u] : lo[u] + (hi[u] - lo[u]) * i / n;
          p[v] = j == n ? hi[v] : lo[v] + (hi[v] - lo[v]) * j / n;
          grid.push_back(vertex(p));
        }
      auto at = [&](int i, int j) { return grid[static_cast<std::size_t>(j * (n + 1) + i)]; };
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          m.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
          m.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
        }
    }
  // Weld the shared corners and edges of the faces, as read_stl does.
  TriangleMesh welded;
  std::vector<std::uint32_t> index(m.vertices.size());
  for (std::size_t k = 0; k < m.vertices.size(); ++k) {
    std::size_t found = welded.vertices.size();
    for (std::size_t q = 0; q < welded.vertices.size(); ++q)
      if (welded.vertices[q] == m.vertices[k])
        found = q;
    if (found == welded.vertices.size())
      welded.vertices.push_back(m.vertices[k]);
    index[k] = static_cast<std::uint32_t>(found);
  }
  for (const auto& t : m.triangles)
    welded.triangles.push_back({index[t[0]], index[t[1]], index[t[2]]});
  return welded;
}

Eigen::Vector3d corner_of(const TriangleMesh& m, const std::array<std::uint32_t, 3>& t, int k) {
  return m.vertices[t[static_cast<std::size_t>(k)]];
}

void write_ascii(const fs::path& path, const TriangleMesh& m) {
  std::FILE* f = std::fopen(path.string().c_str(), "w");
  REQUIRE(f);
  std::fprintf(f, "solid test\n");
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d a = corner_of(m, t, 0), b = corner_of(m, t, 1), c = corner_of(m, t, 2);
    const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
    std::fprintf(f, "  facet normal %.9g %.9g %.9g\n    outer loop\n", n.x(), n.y(), n.z());
    for (const Eigen::Vector3d& v : {a, b, c})
      std::fprintf(f, "      vertex %.17g %.17g %.17g\n", v.x(), v.y(), v.z());
    std::fprintf(f, "    endloop\n  endfacet\n");
  }
  std::fprintf(f, "endsolid test\n");
  std::fclose(f);
}

void put_u32(std::string& s, std::uint32_t v) {
  for (int k = 0; k < 4; ++k)
    s.push_back(static_cast<char>((v >> (8 * k)) & 0xff));
}

// A binary STL; `header` is its first 80 bytes (padded with spaces).
void write_binary(const fs::path& path, const TriangleMesh& m, std::string header = "binary") {
  header.resize(80, ' ');
  std::string s = header;
  put_u32(s, static_cast<std::uint32_t>(m.triangles.size()));
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d a = corner_of(m, t, 0), b = corner_of(m, t, 1), c = corner_of(m, t, 2);
    const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
    for (const Eigen::Vector3d& v : {n, a, b, c})
      for (int q = 0; q < 3; ++q)
        put_u32(s, std::bit_cast<std::uint32_t>(static_cast<float>(v[q])));
    s += std::string(2, '\0');
  }
  std::ofstream(path, std::ios::binary) << s;
}

std::string read_error(const fs::path& path) {
  try {
    read_stl(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no error)";
}

Wall3 builtin_box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  Wall3 w;
  w.name = "box";
  w.shape = Wall3::Shape::box;
  w.min = lo;
  w.max = hi;
  return w;
}

Wall3 mesh_wall(TriangleMesh m, bool material_inside) {
  Wall3 w;
  w.name = "mesh";
  w.shape = Wall3::Shape::mesh;
  w.mesh = std::make_shared<const MeshSurface>(std::move(m));
  w.material_inside = material_inside;
  return w;
}

// The distance to the nearest triangle by a search of every one (Ericson's closest
// point, here by minimising over the triangle's barycentric parameters in closed form per
// region: the face's plane when the projection is inside, else the nearest edge segment).
double brute_distance(const TriangleMesh& m, const Eigen::Vector3d& p) {
  auto segment = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
    return (p - (a + t * (b - a))).norm();
  };
  double best = std::numeric_limits<double>::infinity();
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d a = corner_of(m, t, 0), b = corner_of(m, t, 1), c = corner_of(m, t, 2);
    const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
    const Eigen::Vector3d q = p - n.dot(p - a) * n;
    const bool inside = (b - a).cross(q - a).dot(n) >= 0.0 && (c - b).cross(q - b).dot(n) >= 0.0 &&
                        (a - c).cross(q - c).dot(n) >= 0.0;
    const double d =
        inside ? std::abs(n.dot(p - a)) : std::min({segment(a, b), segment(b, c), segment(c, a)});
    best = std::min(best, d);
  }
  return best;
}

// An icosahedron subdivided `levels` times, its vertices on the sphere of `radius`.
TriangleMesh icosphere(double radius, int levels) {
  const double g = (1.0 + std::sqrt(5.0)) / 2.0;
  TriangleMesh m;
  for (const auto& v :
       {Eigen::Vector3d(-1, g, 0), Eigen::Vector3d(1, g, 0), Eigen::Vector3d(-1, -g, 0),
        Eigen::Vector3d(1, -g, 0), Eigen::Vector3d(0, -1, g), Eigen::Vector3d(0, 1, g),
        Eigen::Vector3d(0, -1, -g), Eigen::Vector3d(0, 1, -g), Eigen::Vector3d(g, 0, -1),
        Eigen::Vector3d(g, 0, 1), Eigen::Vector3d(-g, 0, -1), Eigen::Vector3d(-g, 0, 1)})
    m.vertices.push_back(v.normalized() * radius);
  m.triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                 {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                 {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                 {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> middle;
    auto mid = [&](std::uint32_t a, std::uint32_t b) {
      const auto key = std::minmax(a, b);
      const auto it = middle.find(key);
      if (it != middle.end())
        return it->second;
      m.vertices.push_back((m.vertices[a] + m.vertices[b]).normalized() * radius);
      return middle[key] = static_cast<std::uint32_t>(m.vertices.size() - 1);
    };
    std::vector<std::array<std::uint32_t, 3>> finer;
    for (const auto& t : m.triangles) {
      const std::uint32_t ab = mid(t[0], t[1]), bc = mid(t[1], t[2]), ca = mid(t[2], t[0]);
      finer.push_back({t[0], ab, ca});
      finer.push_back({t[1], bc, ab});
      finer.push_back({t[2], ca, bc});
      finer.push_back({ab, bc, ca});
    }
    m.triangles = std::move(finer);
  }
  return m;
}

}  // namespace

TEST_CASE("ASCII and binary STL of one cube read to the same mesh", "[sph][mesh]") {
  TempDir dir("grainflow-mesh");
  const TriangleMesh cube = box_mesh({-0.5, 0.0, 0.25}, {1.5, 0.75, 2.0});
  write_ascii(dir.path / "cube_ascii.stl", cube);
  write_binary(dir.path / "cube_binary.stl", cube);
  // A binary file whose header begins with "solid", as some exporters write it.
  write_binary(dir.path / "cube_solid_header.stl", cube, "solid cube");
  const TriangleMesh a = read_stl(dir.path / "cube_ascii.stl");
  for (const char* name : {"cube_binary.stl", "cube_solid_header.stl"}) {
    INFO(name);
    const TriangleMesh b = read_stl(dir.path / name);
    REQUIRE(b.vertices.size() == a.vertices.size());
    REQUIRE(b.triangles.size() == a.triangles.size());
    CHECK(b.vertices == a.vertices);
    CHECK(b.triangles == a.triangles);
  }
  // Welded: a cube's 8 corners, each listed by 4 to 6 of the 12 facets.
  CHECK(a.vertices.size() == 8);
  CHECK(a.triangles.size() == 12);
  // The facets of the file in its order, corner by corner.
  REQUIRE(a.triangles.size() == cube.triangles.size());
  for (std::size_t t = 0; t < a.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k)
      CHECK(corner_of(a, a.triangles[t], k) == corner_of(cube, cube.triangles[t], k));
  CHECK(find_defects(a).closed());
  CHECK(MeshSurface(a).volume() == Approx(2.0 * 0.75 * 1.75).epsilon(1e-14));
}

TEST_CASE("bad STL files are refused with the reason", "[sph][mesh]") {
  TempDir dir("grainflow-mesh");
  const TriangleMesh cube = box_mesh({0, 0, 0}, {1, 1, 1});
  write_binary(dir.path / "cube.stl", cube);
  {
    std::ifstream in(dir.path / "cube.stl", std::ios::binary);
    std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    all.resize(all.size() - 30);
    std::ofstream(dir.path / "truncated.stl", std::ios::binary) << all;
  }
  CHECK_THAT(read_error(dir.path / "truncated.stl"),
             Catch::Contains("truncated.stl") && Catch::Contains("truncated binary STL") &&
                 Catch::Contains("12 triangles") && Catch::Contains("684 bytes") &&
                 Catch::Contains("654"));
  std::ofstream(dir.path / "text.stl") << "This is a text file of notes, not a mesh; it is longer "
                                          "than 84 bytes so that it could be a binary STL.\n";
  CHECK_THAT(read_error(dir.path / "text.stl"), Catch::Contains("not an STL"));
  std::ofstream(dir.path / "short.stl") << "hello";
  CHECK_THAT(read_error(dir.path / "short.stl"), Catch::Contains("not an STL"));
  CHECK_THAT(read_error(dir.path / "missing.stl"),
             Catch::Contains("missing.stl") && Catch::Contains("cannot be opened"));
  std::ofstream(dir.path / "nan.stl")
      << "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n"
         "vertex 1 0 nan\nvertex 0 1 0\nendloop\nendfacet\nendsolid x\n";
  CHECK_THAT(read_error(dir.path / "nan.stl"),
             Catch::Contains("line 5") && Catch::Contains("non-finite"));
  std::ofstream(dir.path / "cut.stl") << "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n"
                                         "vertex 1 0 0\n";
  CHECK_THAT(read_error(dir.path / "cut.stl"), Catch::Contains("expected 'vertex'"));
  std::ofstream(dir.path / "empty.stl") << "solid x\nendsolid x\n";
  CHECK_THAT(read_error(dir.path / "empty.stl"), Catch::Contains("no triangle"));
  write_binary(dir.path / "empty_binary.stl", TriangleMesh{});
  CHECK_THAT(read_error(dir.path / "empty_binary.stl"), Catch::Contains("no triangle"));
  TriangleMesh inf = cube;
  inf.vertices[3].y() = std::numeric_limits<double>::infinity();
  write_binary(dir.path / "inf.stl", inf);
  CHECK_THAT(read_error(dir.path / "inf.stl"), Catch::Contains("non-finite"));
}

TEST_CASE("open and inside-out meshes", "[sph][mesh]") {
  TriangleMesh open = box_mesh({0, 0, 0}, {1, 1, 1});
  open.triangles.pop_back();
  const MeshDefects d = find_defects(open);
  CHECK(d.open_edges == 3);
  CHECK(d.nonmanifold_edges == 0);
  CHECK_FALSE(d.closed());
  CHECK_THROWS_WITH(MeshSurface(open),
                    Catch::Contains("not closed") && Catch::Contains("3 open edges"));

  // One triangle turned: its three edges run the same way as their neighbours'.
  TriangleMesh turned = box_mesh({0, 0, 0}, {1, 1, 1});
  std::swap(turned.triangles[4][1], turned.triangles[4][2]);
  CHECK(find_defects(turned).misoriented_edges == 3);
  CHECK_THROWS_WITH(MeshSurface(turned), Catch::Contains("oriented alike"));

  // Every triangle turned: a closed mesh inside out, flipped to face outward.
  TriangleMesh inverted = box_mesh({0, 0, 0}, {1, 1, 1});
  for (auto& t : inverted.triangles)
    std::swap(t[0], t[1]);
  const MeshSurface flipped(inverted);
  const MeshSurface right(box_mesh({0, 0, 0}, {1, 1, 1}));
  CHECK(flipped.flipped());
  CHECK_FALSE(right.flipped());
  CHECK(flipped.volume() == Approx(1.0));
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.5, 0.5, 0.5), Eigen::Vector3d(2, 0.5, 0.5),
                                   Eigen::Vector3d(-1, -1, -1), Eigen::Vector3d(0.9, 0.2, 0.4)}) {
    CHECK(flipped.distance(p).distance == right.distance(p).distance);
    CHECK(flipped.distance(p).normal == right.distance(p).normal);
  }
  CHECK(flipped.distance({0.5, 0.5, 0.5}).distance == -0.5);
}

TEST_CASE("a cube mesh's signed distance is the box shape's", "[sph][mesh]") {
  const Eigen::Vector3d lo(-0.25, 0.0, 0.5), hi(0.75, 0.5, 1.25);
  const Wall3 box = builtin_box(lo, hi);
  std::mt19937_64 rng(7);
  for (int n : {1, 4}) {
    INFO("each face cut into " << n << " x " << n << " squares");
    const Wall3 inside = mesh_wall(box_mesh(lo, hi, n), true);
    const Wall3 outside = mesh_wall(box_mesh(lo, hi, n), false);
    CHECK(inside.mesh->mesh().triangles.size() == static_cast<std::size_t>(12 * n * n));
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    int edges = 0, inner = 0;
    double worst = 0.0, worst_normal = 0.0;
    for (int k = 0; k < 20000; ++k) {
      // Half the points within 0.05 of the box (its edges and corners), half in a box
      // three times its size.
      const Eigen::Vector3d centre = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
      Eigen::Vector3d p;
      if (k % 2 == 0) {
        for (int a = 0; a < 3; ++a)
          p[a] = centre[a] + 3.0 * half[a] * u(rng);
      } else {
        for (int a = 0; a < 3; ++a)
          p[a] = (u(rng) < 0.0 ? lo[a] : hi[a]) + 0.05 * u(rng);
        const int a = static_cast<int>(rng() % 3);  // on a face, an edge or a corner
        if (rng() % 3 == 0)
          p[a] = centre[a] + half[a] * u(rng);
      }
      const SurfaceDistance b = surface_distance(box, p);
      const SurfaceDistance m = surface_distance(inside, p);
      const SurfaceDistance o = surface_distance(outside, p);
      worst =
          std::max({worst, std::abs(m.distance - b.distance), std::abs(o.distance + b.distance)});
      worst_normal =
          std::max({worst_normal, (m.normal - b.normal).norm(), (o.normal + b.normal).norm()});
      CHECK(m.edge == b.edge);
      CHECK(o.edge == b.edge);
      edges += b.edge;
      inner += b.distance > 0.0;
    }
    CHECK(worst < 1e-12);
    CHECK(worst_normal < 1e-12);
    CHECK(edges > 1000);  // the edges and corners were sampled
    CHECK(inner > 1000);
    // Far from the box, both sides.
    for (const Eigen::Vector3d& p :
         {Eigen::Vector3d(40, -30, 20), Eigen::Vector3d(0.25, 0.2, 0.875)}) {
      CHECK(std::abs(surface_distance(inside, p).distance - surface_distance(box, p).distance) <
            1e-12);
      CHECK(surface_distance(outside, p).normal == -surface_distance(box, p).normal);
    }
  }
}

TEST_CASE("the hierarchy finds the nearest triangle of a sphere", "[sph][mesh]") {
  const TriangleMesh sphere = icosphere(0.3, 3);  // 1280 triangles
  const MeshSurface surface(sphere);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double worst = 0.0;
  int wrong_side = 0, sharp = 0;
  for (int k = 0; k < 3000; ++k) {
    const Eigen::Vector3d p(u(rng), u(rng), u(rng));
    const MeshDistance d = surface.distance(p);
    worst = std::max(worst, std::abs(std::abs(d.distance) - brute_distance(sphere, p)));
    // Convex: inside exactly where every face's plane has the point behind it.
    bool behind_all = true;
    for (const auto& t : sphere.triangles) {
      const Eigen::Vector3d a = corner_of(sphere, t, 0);
      const Eigen::Vector3d n = (corner_of(sphere, t, 1) - a).cross(corner_of(sphere, t, 2) - a);
      behind_all = behind_all && n.dot(p - a) < 0.0;
    }
    wrong_side += (d.distance < 0.0) != behind_all;
    sharp += d.sharp;
    CHECK(d.normal.norm() == Approx(1.0));
  }
  CHECK(worst < 1e-14);
  CHECK(wrong_side == 0);
  // Neighbouring faces of a 1280-face sphere are about 4.5° apart: no edge is sharp.
  CHECK(sharp == 0);
  // The coarse icosahedron's faces are 41.8° apart: the nearest edges are sharp.
  const MeshSurface coarse(icosphere(0.3, 0));
  CHECK(coarse.distance({0.0, 2.0, 0.0}).sharp);
}

namespace {

Particles cuboid(const Eigen::Vector3d& lo, const Eigen::Vector3d& size, double dx,
                 const Material& m) {
  Particles p;
  p.dim = 3;
  const auto nx = std::lround(size.x() / dx), ny = std::lround(size.y() / dx),
             nz = std::lround(size.z() / dx);
  std::int64_t id = 0;
  for (long k = 0; k < nz; ++k)
    for (long j = 0; j < ny; ++j)
      for (long i = 0; i < nx; ++i)
        p.add(lo.x() + (static_cast<double>(i) + 0.5) * dx,
              lo.y() + (static_cast<double>(j) + 0.5) * dx,
              lo.z() + (static_cast<double>(k) + 0.5) * dx, m.density * dx * dx * dx, m.density, 0,
              id++);
  return p;
}

SolverSetup setup_with(const std::vector<Wall3>& walls, double dx, const Material& m,
                       const Domain& domain) {
  SolverSetup setup;
  setup.params.geometry = Geometry::three_d;
  setup.params.spacing = dx;
  setup.materials = {m};
  setup.walls_3d = walls;
  setup.domain = domain;
  return setup;
}

// Runs `steps` steps and returns the particles.
Particles run(const SolverSetup& setup, Particles p, int steps) {
  Solver3 solver(setup, std::move(p));
  for (int k = 0; k < steps; ++k)
    solver.step();
  return solver.particles();
}

void check_identical(const Particles& a, const Particles& b) {
  REQUIRE(a.size() == b.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    differ += a.id[i] != b.id[i] || a.x[i] != b.x[i] || a.y[i] != b.y[i] || a.z[i] != b.z[i] ||
              a.vx[i] != b.vx[i] || a.vy[i] != b.vy[i] || a.vz[i] != b.vz[i] ||
              a.sxx[i] != b.sxx[i] || a.syy[i] != b.syy[i] || a.szz[i] != b.szz[i] ||
              a.sxy[i] != b.sxy[i] || a.sxz[i] != b.sxz[i] || a.syz[i] != b.syz[i] ||
              a.density[i] != b.density[i];
  CHECK(differ == 0);
}

}  // namespace

TEST_CASE("3-D runs with mesh walls are bit for bit those with the built-in shapes",
          "[sph][mesh][3d]") {
  omp_set_num_threads(1);
  const double dx = 0.004;
  const Material m = test::sand(30.0, 0.01);
  SECTION("sand poured sideways in a box given as 12 triangles, the material inside") {
    const Eigen::Vector3d lo(0.0, 0.0, 0.0), hi(0.032, 0.048, 0.024);
    Particles p = cuboid({0.0, 0.0, 0.0}, {0.016, 0.032, 0.024}, dx, m);
    p.vx.assign(p.size(), 0.6);  // thrown at the far wall
    const Domain domain{-0.05, 0.08, -0.05, 0.1, -0.05, 0.07};
    Wall3 box = builtin_box(lo, hi);
    box.friction = 0.4;
    Wall3 mesh = mesh_wall(box_mesh(lo, hi), true);
    mesh.friction = 0.4;
    const Particles a = run(setup_with({box}, dx, m, domain), p, 300);
    const Particles b = run(setup_with({mesh}, dx, m, domain), p, 300);
    check_identical(a, b);
    // The run moved the sand, against the far wall.
    double max_x = 0.0;
    for (double x : a.x)
      max_x = std::max(max_x, x);
    CHECK(max_x > 0.016 + dx);
  }
  SECTION("a block slumping on a floor given as a slab, the material outside") {
    Particles p = cuboid({0.012, 0.0, 0.012}, {0.016, 0.024, 0.016}, dx, m);
    const Domain domain{-0.02, 0.06, -0.03, 0.06, -0.02, 0.06};
    Wall3 floor;  // the plane y = 0, the material above
    floor.name = "floor";
    floor.friction = 0.5;
    // A slab whose sides and bottom lie beyond the domain's reach: only its top acts.
    Wall3 slab = mesh_wall(box_mesh({-0.5, -0.5, -0.5}, {0.5, 0.0, 0.5}), false);
    slab.friction = 0.5;
    const Particles a = run(setup_with({floor}, dx, m, domain), p, 300);
    const Particles b = run(setup_with({slab}, dx, m, domain), p, 300);
    check_identical(a, b);
    double min_y = 1.0, max_x = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      min_y = std::min(min_y, a.y[i]);
      max_x = std::max(max_x, a.x[i]);
    }
    CHECK(min_y > 0.0);
    CHECK(max_x > 0.0265);  // it spread (from 0.026)
  }
}

// The cost of mesh walls in a 3-D run: a column of sand in a box, the built-in box against
// the box as 12 triangles and as finely cut meshes. Not run by default; run it with
// `sph_mesh_test "[timing]"`.
TEST_CASE("timing: a 3-D run in a box and in box meshes", "[.][timing]") {
  omp_set_num_threads(1);
  const double dx = 0.004;
  const Material m = test::sand(30.0, 0.01);
  const Eigen::Vector3d lo(0.0, 0.0, 0.0), hi(0.048, 0.2, 0.048);
  const Particles p = cuboid({0.0, 0.0, 0.0}, {0.048, 0.08, 0.048}, dx, m);
  const Domain domain{-0.05, 0.1, -0.05, 0.3, -0.05, 0.1};
  auto time_of = [&](const Wall3& wall, const char* label) {
    const SolverSetup setup = setup_with({wall}, dx, m, domain);
    const auto t0 = std::chrono::steady_clock::now();
    Solver3 solver(setup, p);
    const auto t1 = std::chrono::steady_clock::now();
    for (int k = 0; k < 200; ++k)
      solver.step();
    const auto t2 = std::chrono::steady_clock::now();
    const double setup_s = std::chrono::duration<double>(t1 - t0).count();
    const double step_ms = std::chrono::duration<double>(t2 - t1).count() / 200 * 1e3;
    WARN(label << ": " << p.size() << " particles, set-up " << setup_s << " s, " << step_ms
               << " ms per step");
    return solver.particles();
  };
  const Particles box = time_of(builtin_box(lo, hi), "built-in box");
  const Particles twelve = time_of(mesh_wall(box_mesh(lo, hi), true), "box of 12 triangles");
  check_identical(box, twelve);
  time_of(mesh_wall(box_mesh(lo, hi, 16), true), "box of 3072 triangles");
  time_of(mesh_wall(box_mesh(lo, hi, 29), true), "box of 10092 triangles");
  // A measure of the query alone: points throughout the domain.
  const Wall3 fine = mesh_wall(box_mesh(lo, hi, 29), true);
  const Wall3 builtin = builtin_box(lo, hi);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::Vector3d> points(200000);
  for (auto& q : points)
    q = {-0.05 + 0.15 * u(rng), -0.05 + 0.35 * u(rng), -0.05 + 0.15 * u(rng)};
  // Points in the order of the solver's particles: the lattice of the material, row by row.
  std::vector<Eigen::Vector3d> lattice;
  for (std::size_t i = 0; i < p.size(); ++i)
    lattice.push_back({p.x[i], p.y[i], p.z[i]});
  for (const Wall3* w : {&builtin, &fine}) {
    double sum = 0.0;
    const auto t0 = std::chrono::steady_clock::now();
    for (int rep = 0; rep < 50; ++rep)
      for (const auto& q : lattice)
        sum += surface_distance(*w, q).distance;
    const double ns = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() /
                      static_cast<double>(50 * lattice.size()) * 1e9;
    WARN((w == &builtin ? "built-in box" : "10092 triangles")
         << ", material lattice: " << ns << " ns per query (sum " << sum << ")");
  }
  for (const Wall3* w : {&builtin, &fine}) {
    double sum = 0.0;
    const auto t0 = std::chrono::steady_clock::now();
    for (const auto& q : points)
      sum += surface_distance(*w, q).distance;
    const double ns = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() /
                      static_cast<double>(points.size()) * 1e9;
    WARN((w == &builtin ? "built-in box" : "10092 triangles")
         << ": " << ns << " ns per query (sum " << sum << ")");
  }
}

TEST_CASE("a mesh wall for viewers: its triangles and its trace on a section", "[sph][mesh]") {
  const Eigen::Vector3d lo(0.0, 0.0, 0.0), hi(0.04, 0.06, 0.02);
  const Wall3 mesh = mesh_wall(box_mesh(lo, hi, 2), true);
  const Wall3 box = builtin_box(lo, hi);
  const Box3 domain{{-0.01, -0.01, -0.01}, {0.05, 0.07, 0.03}};
  CHECK(wall_surface(mesh, domain).triangles.size() == 12 * 4);
  // Beyond the domain, nothing.
  CHECK(wall_surface(mesh, Box3{{1, 1, 1}, {2, 2, 2}}).triangles.empty());
  // Its trace on z = 0.013 (moved by d) is the box's rectangle, cut into segments.
  const Eigen::Vector3d d(0.003, -0.002, 0.001);
  double length = 0.0, box_length = 0.0;
  Eigen::Vector2d lo2 = Eigen::Vector2d::Constant(1.0), hi2 = -lo2;
  for (const auto& line : section_traces(mesh, d, 0.013, domain))
    for (std::size_t k = 0; k + 1 < line.size(); ++k) {
      length += (line[k + 1] - line[k]).norm();
      lo2 = lo2.cwiseMin(line[k]).cwiseMin(line[k + 1]);
      hi2 = hi2.cwiseMax(line[k]).cwiseMax(line[k + 1]);
    }
  for (const auto& line : section_traces(box, d, 0.013, domain))
    for (std::size_t k = 0; k + 1 < line.size(); ++k)
      box_length += (line[k + 1] - line[k]).norm();
  CHECK(length == Approx(box_length).epsilon(1e-12));
  CHECK(length == Approx(2.0 * (0.04 + 0.06)).epsilon(1e-12));
  CHECK((lo2 - Eigen::Vector2d(0.003, -0.002)).norm() < 1e-15);
  CHECK((hi2 - Eigen::Vector2d(0.043, 0.058)).norm() < 1e-15);
  CHECK(section_traces(mesh, d, 0.5, domain).empty());  // the plane misses it
}
