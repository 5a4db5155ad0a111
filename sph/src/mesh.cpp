#include "grainflow/sph/mesh.h"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <unordered_map>

#include <Eigen/Geometry>

namespace grainflow::sph {

namespace {

// ---------------------------------------------------------------- reading STL files

[[noreturn]] void fail(const std::filesystem::path& path, const std::string& what) {
  throw std::runtime_error("STL file " + path.string() + ": " + what);
}

std::string point_text(const Eigen::Vector3d& p) {
  std::ostringstream out;
  out << "(" << p.x() << ", " << p.y() << ", " << p.z() << ")";
  return out.str();
}

std::string read_all(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    fail(path, "cannot be opened (does it exist?)");
  std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad())
    fail(path, "could not be read");
  return data;
}

bool equal_ignoring_case(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return (x | 0x20) == (y | 0x20);
         });
}

bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v';
}

// Whether the file begins (after white space) with the word "solid", as ASCII STL does.
bool begins_with_solid(const std::string& data) {
  std::size_t i = 0;
  while (i < data.size() && is_space(data[i]))
    ++i;
  return data.size() - i >= 5 &&
         equal_ignoring_case(std::string_view(data).substr(i, 5), "solid") &&
         (data.size() - i == 5 || is_space(data[i + 5]));
}

// Vertices repeated per facet become one where their coordinates are equal (−0 and +0
// alike).
class Welder {
 public:
  explicit Welder(TriangleMesh& mesh) : mesh_(mesh) {}
  std::uint32_t add(const Eigen::Vector3d& v) {
    Key key;
    for (int a = 0; a < 3; ++a)
      key[static_cast<std::size_t>(a)] = std::bit_cast<std::uint64_t>(v[a] + 0.0);
    const auto [at, inserted] =
        index_.try_emplace(key, static_cast<std::uint32_t>(mesh_.vertices.size()));
    if (inserted)
      mesh_.vertices.push_back(v + Eigen::Vector3d::Zero());
    return at->second;
  }

 private:
  using Key = std::array<std::uint64_t, 3>;
  struct Hash {
    std::size_t operator()(const Key& k) const {
      std::uint64_t h = 0x9e3779b97f4a7c15ull;
      for (std::uint64_t x : k)
        h = (h ^ x) * 0xff51afd7ed558ccdull ^ (h >> 29);
      return static_cast<std::size_t>(h);
    }
  };
  TriangleMesh& mesh_;
  std::unordered_map<Key, std::uint32_t, Hash> index_;
};

// The words of an ASCII STL, with the line each is on.
class Words {
 public:
  explicit Words(const std::string& data) : data_(data) {}
  std::string_view next() {
    while (pos_ < data_.size() && is_space(data_[pos_]))
      line_ += data_[pos_++] == '\n';
    const std::size_t start = pos_;
    while (pos_ < data_.size() && !is_space(data_[pos_]))
      ++pos_;
    return std::string_view(data_).substr(start, pos_ - start);
  }
  void skip_line() {
    while (pos_ < data_.size() && data_[pos_] != '\n')
      ++pos_;
  }
  int line() const { return line_; }

 private:
  const std::string& data_;
  std::size_t pos_ = 0;
  int line_ = 1;
};

// A word as an error message shows it.
std::string found(std::string_view w) {
  if (w.empty())
    return "the end of the file";
  std::string s(1, '\'');
  s.append(w);
  s.push_back('\'');
  return s;
}

void read_ascii(const std::filesystem::path& path, const std::string& data, TriangleMesh& mesh) {
  Words words(data);
  Welder welder(mesh);
  auto syntax = [&](const std::string& what) {
    fail(path, "line " + std::to_string(words.line()) + ": " + what);
  };
  auto expect = [&](std::string_view word) {
    const std::string_view w = words.next();
    if (!equal_ignoring_case(w, word))
      syntax("expected " + found(word) + ", found " + found(w));
  };
  auto number = [&](bool must_be_finite) {
    const std::string_view w = words.next();
    double v = 0.0;
    const auto [end, error] = std::from_chars(w.data(), w.data() + w.size(), v);
    if (w.empty() || error != std::errc() || end != w.data() + w.size())
      syntax("expected a number, found " + found(w));
    if (must_be_finite && !std::isfinite(v))
      syntax("a non-finite coordinate (" + std::string(w) + ")");
    return v;
  };
  expect("solid");
  words.skip_line();  // the solid's name
  for (;;) {
    const std::string_view w = words.next();
    if (w.empty())
      syntax("the file ends without 'endsolid' (truncated?)");
    if (equal_ignoring_case(w, "endsolid")) {
      words.skip_line();
      const std::string_view after = words.next();
      if (after.empty())
        return;
      if (!equal_ignoring_case(after, "solid"))
        syntax("expected 'solid' or the end of the file after 'endsolid', found " + found(after));
      words.skip_line();
      continue;
    }
    if (!equal_ignoring_case(w, "facet"))
      syntax("expected 'facet' or 'endsolid', found " + found(w));
    expect("normal");
    for (int a = 0; a < 3; ++a)
      number(false);  // the stored normal is ignored: the vertex order defines it
    expect("outer");
    expect("loop");
    std::array<std::uint32_t, 3> t{};
    for (std::uint32_t& index : t) {
      expect("vertex");
      Eigen::Vector3d v;
      for (int a = 0; a < 3; ++a)
        v[a] = number(true);
      index = welder.add(v);
    }
    expect("endloop");
    expect("endfacet");
    mesh.triangles.push_back(t);
  }
}

std::uint32_t little_endian_u32(const char* p) {
  std::uint32_t v = 0;
  for (int k = 3; k >= 0; --k)
    v = (v << 8) | static_cast<unsigned char>(p[k]);
  return v;
}

// Binary STL: an 80-byte header, the triangle count (uint32), and per triangle 50 bytes:
// the normal and three vertices as little-endian float32, and a 2-byte attribute.
void read_binary(const std::filesystem::path& path, const std::string& data, TriangleMesh& mesh) {
  const std::uint32_t count = little_endian_u32(data.data() + 80);
  Welder welder(mesh);
  mesh.triangles.reserve(count);
  for (std::uint32_t f = 0; f < count; ++f) {
    const char* facet = data.data() + 84 + 50 * static_cast<std::size_t>(f);
    std::array<std::uint32_t, 3> t{};
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d v;
      for (int a = 0; a < 3; ++a) {
        const float c = std::bit_cast<float>(little_endian_u32(facet + 12 * (k + 1) + 4 * a));
        if (!std::isfinite(c))
          fail(path, "triangle " + std::to_string(f + 1) + " has a non-finite coordinate");
        v[a] = static_cast<double>(c);
      }
      t[static_cast<std::size_t>(k)] = welder.add(v);
    }
    mesh.triangles.push_back(t);
  }
}

// ------------------------------------------------------------------ the mesh's features

std::uint64_t edge_key(std::uint32_t u, std::uint32_t v) {
  return (static_cast<std::uint64_t>(std::min(u, v)) << 32) | std::max(u, v);
}

Eigen::Vector3d corner(const TriangleMesh& m, std::uint32_t t, int k) {
  return m.vertices[m.triangles[t][static_cast<std::size_t>(k)]];
}

bool degenerate(const TriangleMesh& m, std::uint32_t t) {
  const auto& v = m.triangles[t];
  if (v[0] == v[1] || v[1] == v[2] || v[2] == v[0])
    return true;
  const Eigen::Vector3d a = corner(m, t, 0);
  return (corner(m, t, 1) - a).cross(corner(m, t, 2) - a).squaredNorm() == 0.0;
}

// Normals closer than this in cosine lie in one plane (about 1.4e-6 rad: the normals of
// coplanar triangles differ by round-off only).
constexpr double kCoplanarCos = 1.0 - 1e-12;
// An edge or corner whose faces are further apart than 10° is sharp.
const double kSharpCos = std::cos(10.0 * std::numbers::pi / 180.0);

// The squared distance from p to the box [lo, hi] (0 inside).
double box_distance2(const Eigen::Vector3d& p, const Eigen::Vector3d& lo,
                     const Eigen::Vector3d& hi) {
  return (p.cwiseMax(lo).cwiseMin(hi) - p).squaredNorm();
}

// The feature of a triangle nearest to p: Ericson (2005) §5.1.5, ClosestPtPointTriangle,
// its Voronoi regions tested in the same order; vertex k is a, b, c; edge k is ab, bc, ca.
enum class Feature : std::uint8_t { face, edge, vertex };
struct Nearest {
  Feature feature = Feature::face;
  int k = 0;
};
Nearest nearest_feature(const MeshSurface::Triangle& t, const Eigen::Vector3d& p) {
  const Eigen::Vector3d ab = t.b - t.a, ac = t.c - t.a;
  const Eigen::Vector3d ap = p - t.a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0)
    return {Feature::vertex, 0};
  const Eigen::Vector3d bp = p - t.b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3)
    return {Feature::vertex, 1};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0)
    return {Feature::edge, 0};
  const Eigen::Vector3d cp = p - t.c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6)
    return {Feature::vertex, 2};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0)
    return {Feature::edge, 2};
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0)
    return {Feature::edge, 1};
  return {Feature::face, 0};
}

// The vector from the nearest point of a feature to p. Each feature's own formula, the
// same whichever triangle found it (an edge from its lower-numbered vertex), so that the
// answer does not depend on the order of the search: p's offset from the face's plane,
// its part normal to the edge's line, its offset from the vertex.
struct Offset {
  Eigen::Vector3d v;
  double distance2;
};

// Splits the triangles order[begin, end) in two and returns where the second part
// begins: at the binned surface area heuristic's best plane (Wald 2007, "On fast
// construction of SAH-based bounding volume hierarchies"), the cost of a part its
// triangle count times its box's surface area (how likely a query is to reach into
// it). It puts the flat faces of a box or a die into boxes of their own,
// thin, whose distance bound is tight, where a median split would put parts of
// opposite faces in one box whose bound is zero all through the inside. Where all the
// centroids fall into one bin, at the median along the longest extent.
std::uint32_t split(std::vector<std::uint32_t>& order, std::uint32_t begin, std::uint32_t end,
                    const Eigen::Vector3d& clo, const Eigen::Vector3d& chi,
                    const std::vector<MeshSurface::Triangle>& faces,
                    const std::vector<Eigen::Vector3d>& centroid) {
  constexpr int kBins = 32;
  struct Bin {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector3d hi = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());
    std::uint32_t count = 0;
    void add(const Eigen::Vector3d& l, const Eigen::Vector3d& h) {
      lo = lo.cwiseMin(l);
      hi = hi.cwiseMax(h);
    }
    double area() const {
      if (count == 0)
        return 0.0;
      const Eigen::Vector3d e = hi - lo;
      return e.x() * e.y() + e.y() * e.z() + e.z() * e.x();
    }
  };
  const Eigen::Vector3d extent = chi - clo;
  auto bin_of = [&](std::uint32_t t, int axis) {
    const double f = (centroid[t][axis] - clo[axis]) / extent[axis] * kBins;
    return std::clamp(static_cast<int>(f), 0, kBins - 1);
  };
  double best_cost = std::numeric_limits<double>::infinity();
  int best_axis = -1, best_bin = 0;
  for (int axis = 0; axis < 3; ++axis) {
    if (!(extent[axis] > 0.0))
      continue;
    std::array<Bin, kBins> bins;
    for (std::uint32_t i = begin; i < end; ++i) {
      const MeshSurface::Triangle& f = faces[order[i]];
      Bin& b = bins[static_cast<std::size_t>(bin_of(order[i], axis))];
      b.add(f.a.cwiseMin(f.b).cwiseMin(f.c), f.a.cwiseMax(f.b).cwiseMax(f.c));
      ++b.count;
    }
    // The cost of the planes between bins k − 1 and k, from both ends.
    std::array<double, kBins> left_cost{};
    Bin left;
    for (int k = 1; k < kBins; ++k) {
      const Bin& b = bins[static_cast<std::size_t>(k - 1)];
      left.add(b.lo, b.hi);
      left.count += b.count;
      left_cost[static_cast<std::size_t>(k)] = left.area() * left.count;
    }
    Bin right;
    for (int k = kBins - 1; k >= 1; --k) {
      const Bin& b = bins[static_cast<std::size_t>(k)];
      right.add(b.lo, b.hi);
      right.count += b.count;
      if (right.count == 0 || right.count == end - begin)
        continue;
      const double cost = left_cost[static_cast<std::size_t>(k)] + right.area() * right.count;
      if (cost < best_cost) {
        best_cost = cost;
        best_axis = axis;
        best_bin = k;
      }
    }
  }
  if (best_axis >= 0) {
    const auto at =
        std::partition(order.begin() + begin, order.begin() + end,
                       [&](std::uint32_t t) { return bin_of(t, best_axis) < best_bin; });
    return static_cast<std::uint32_t>(at - order.begin());
  }
  int axis = 0;
  extent.maxCoeff(&axis);
  const std::uint32_t mid = begin + (end - begin) / 2;
  std::nth_element(order.begin() + begin, order.begin() + mid, order.begin() + end,
                   [&](std::uint32_t x, std::uint32_t y) {
                     return centroid[x][axis] < centroid[y][axis] ||
                            (centroid[x][axis] == centroid[y][axis] && x < y);
                   });
  return mid;
}

}  // namespace

// -------------------------------------------------------------------------- public

TriangleMesh read_stl(const std::filesystem::path& path) {
  const std::string data = read_all(path);
  TriangleMesh mesh;
  const std::uint64_t count = data.size() >= 84 ? little_endian_u32(data.data() + 80) : 0;
  const std::uint64_t expected = 84 + 50 * count;
  // A binary file may begin with "solid" too: its size decides, and the zero bytes that
  // binary numbers hold and text does not.
  if (data.size() >= 84 && expected == data.size()) {
    read_binary(path, data, mesh);
  } else if (begins_with_solid(data) && data.find('\0') == std::string::npos) {
    read_ascii(path, data, mesh);
  } else if (data.size() < 84) {
    fail(path, "not an STL file: " + std::to_string(data.size()) +
                   " bytes, shorter than a binary STL's 84-byte header, and no ASCII 'solid' line");
  } else if (std::all_of(data.begin(), data.begin() + 84,
                         [](char c) { return is_space(c) || (c >= 0x20 && c < 0x7f); })) {
    fail(path, "not an STL file: text that does not begin with 'solid'");
  } else {
    const std::string counts = "its header counts " + std::to_string(count) +
                               " triangles, 84 + 50 * " + std::to_string(count) + " = " +
                               std::to_string(expected) + " bytes, but the file has " +
                               std::to_string(data.size());
    fail(path,
         (data.size() < expected ? "a truncated binary STL: " : "not a binary STL: ") + counts);
  }
  if (mesh.triangles.empty())
    fail(path, "holds no triangle");
  return mesh;
}

std::string MeshDefects::describe() const {
  if (closed())
    return {};
  std::ostringstream out;
  const char* sep = "";
  auto item = [&](std::size_t n, const char* one, const char* many) {
    if (n == 0)
      return;
    out << sep << n << " " << (n == 1 ? one : many);
    sep = ", ";
  };
  item(open_edges, "open edge", "open edges");
  item(nonmanifold_edges, "non-manifold edge (more than two triangles)",
       "non-manifold edges (more than two triangles)");
  item(misoriented_edges, "edge whose two triangles are oriented alike",
       "edges whose two triangles are oriented alike");
  item(degenerate_triangles, "degenerate triangle (no area)", "degenerate triangles (no area)");
  out << " (e.g. at " << point_text(example) << ")";
  return out.str();
}

MeshDefects find_defects(const TriangleMesh& mesh) {
  MeshDefects d;
  bool have_example = false;
  auto example = [&](const Eigen::Vector3d& p) {
    if (!have_example)
      d.example = p;
    have_example = true;
  };
  struct Uses {
    std::uint32_t forward = 0, backward = 0;  // from the lower vertex to the higher, back
  };
  std::unordered_map<std::uint64_t, Uses> uses;
  uses.reserve(mesh.triangles.size() * 2);
  const auto nt = static_cast<std::uint32_t>(mesh.triangles.size());
  for (std::uint32_t t = 0; t < nt; ++t) {
    const auto& v = mesh.triangles[t];
    if (degenerate(mesh, t)) {
      ++d.degenerate_triangles;
      example((corner(mesh, t, 0) + corner(mesh, t, 1) + corner(mesh, t, 2)) / 3.0);
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t u = v[static_cast<std::size_t>(k)],
                          w = v[static_cast<std::size_t>((k + 1) % 3)];
      Uses& e = uses[edge_key(u, w)];
      ++(u < w ? e.forward : e.backward);
    }
  }
  // Counted per edge; the example is the first defective edge in triangle order.
  for (std::uint32_t t = 0; t < nt && !have_example; ++t) {
    if (degenerate(mesh, t))
      continue;
    for (int k = 0; k < 3 && !have_example; ++k) {
      const auto& v = mesh.triangles[t];
      const std::uint32_t u = v[static_cast<std::size_t>(k)],
                          w = v[static_cast<std::size_t>((k + 1) % 3)];
      const Uses& e = uses.at(edge_key(u, w));
      if (!(e.forward == 1 && e.backward == 1))
        example(0.5 * (mesh.vertices[u] + mesh.vertices[w]));
    }
  }
  for (const auto& [key, e] : uses) {
    const std::uint32_t n = e.forward + e.backward;
    if (n == 1)
      ++d.open_edges;
    else if (n > 2)
      ++d.nonmanifold_edges;
    else if (e.forward != 1)
      ++d.misoriented_edges;
  }
  return d;
}

MeshSurface::MeshSurface(TriangleMesh mesh) : mesh_(std::move(mesh)) {
  if (mesh_.triangles.empty())
    throw std::runtime_error("the mesh has no triangle");
  for (const auto& t : mesh_.triangles)
    for (std::uint32_t v : t)
      if (v >= mesh_.vertices.size())
        throw std::runtime_error("a triangle refers to vertex " + std::to_string(v) + " of " +
                                 std::to_string(mesh_.vertices.size()));
  for (const Eigen::Vector3d& v : mesh_.vertices)
    if (!v.allFinite())
      throw std::runtime_error("the mesh has a non-finite vertex");
  const MeshDefects defects = find_defects(mesh_);
  if (!defects.closed())
    throw std::runtime_error("the mesh is not closed: " + defects.describe());
  min_ = max_ = mesh_.vertices[0];
  for (const Eigen::Vector3d& v : mesh_.vertices) {
    min_ = min_.cwiseMin(v);
    max_ = max_.cwiseMax(v);
  }
  // The signed volume, Σ (a − o)·((b − o) × (c − o)) / 6 about the box's centre o (for
  // round-off); negative for a mesh whose triangles face inward, which is flipped.
  const Eigen::Vector3d o = 0.5 * (min_ + max_);
  const auto nt = static_cast<std::uint32_t>(mesh_.triangles.size());
  for (std::uint32_t t = 0; t < nt; ++t)
    volume_ +=
        (corner(mesh_, t, 0) - o).dot((corner(mesh_, t, 1) - o).cross(corner(mesh_, t, 2) - o)) /
        6.0;
  if (!(std::abs(volume_) > 0.0))
    throw std::runtime_error("the mesh encloses no volume");
  if (volume_ < 0.0) {
    for (auto& t : mesh_.triangles)
      std::swap(t[1], t[2]);
    volume_ = -volume_;
    flipped_ = true;
  }

  // Face normals; the edges (each once, from its lower vertex) with the sum of their two
  // faces' normals; the vertices with the angle-weighted sum of theirs.
  std::vector<Triangle> faces(nt);
  std::unordered_map<std::uint64_t, std::uint32_t> edge_index;
  edge_index.reserve(nt * 2);
  std::vector<std::vector<std::uint32_t>> around(mesh_.vertices.size());
  vertices_.assign(mesh_.vertices.size(), Vertex{});
  for (std::uint32_t t = 0; t < nt; ++t) {
    Triangle& f = faces[t];
    f.vertex = mesh_.triangles[t];
    f.a = mesh_.vertices[f.vertex[0]];
    f.b = mesh_.vertices[f.vertex[1]];
    f.c = mesh_.vertices[f.vertex[2]];
    f.normal = (f.b - f.a).cross(f.c - f.a).normalized();
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t u = f.vertex[static_cast<std::size_t>(k)];
      const std::uint32_t w = f.vertex[static_cast<std::size_t>((k + 1) % 3)];
      const auto [at, inserted] =
          edge_index.try_emplace(edge_key(u, w), static_cast<std::uint32_t>(edges_.size()));
      if (inserted) {
        Edge e;
        const std::uint32_t lo = std::min(u, w), hi = std::max(u, w);
        e.origin = mesh_.vertices[lo];
        e.direction = (mesh_.vertices[hi] - mesh_.vertices[lo]).normalized();
        e.pseudo_normal = f.normal;
        edges_.push_back(e);
      } else {
        Edge& e = edges_[at->second];
        const double cos = e.pseudo_normal.dot(f.normal);  // the first face's normal
        e.coplanar = cos > kCoplanarCos;
        e.sharp = cos < kSharpCos;
        e.pseudo_normal += f.normal;
      }
      f.edge[static_cast<std::size_t>(k)] = at->second;
      // The angle of the face at this vertex (Bærentzen & Aanæs 2005, eq. 2's weight).
      const Eigen::Vector3d p = mesh_.vertices[u];
      const Eigen::Vector3d next = mesh_.vertices[w];
      const Eigen::Vector3d prev = mesh_.vertices[f.vertex[static_cast<std::size_t>((k + 2) % 3)]];
      const Eigen::Vector3d e1 = next - p, e2 = prev - p;
      const double angle = std::atan2(e1.cross(e2).norm(), e1.dot(e2));
      vertices_[u].pseudo_normal += angle * f.normal;
      around[u].push_back(t);
    }
  }
  // A corner is sharp where one of its edges is, or where a face is more than 10° off
  // its mean normal (the tip of a finely cut cone); in a plane where all its faces are.
  for (const Triangle& f : faces)
    for (int k = 0; k < 3; ++k)
      vertices_[f.vertex[static_cast<std::size_t>(k)]].sharp |=
          edges_[f.edge[static_cast<std::size_t>(k)]].sharp ||
          edges_[f.edge[static_cast<std::size_t>((k + 2) % 3)]].sharp;
  for (std::size_t v = 0; v < vertices_.size(); ++v) {
    Vertex& vx = vertices_[v];
    const Eigen::Vector3d mean = vx.pseudo_normal.normalized();
    vx.coplanar = true;
    for (std::uint32_t t : around[v]) {
      vx.coplanar = vx.coplanar && faces[t].normal.dot(faces[around[v][0]].normal) > kCoplanarCos;
      vx.sharp = vx.sharp || faces[t].normal.dot(mean) < kSharpCos;
    }
  }

  // The hierarchy: boxes split where the surface area heuristic puts it, down to leaves
  // of at most four triangles.
  std::vector<std::uint32_t> order(nt);
  for (std::uint32_t t = 0; t < nt; ++t)
    order[t] = t;
  std::vector<Eigen::Vector3d> centroid(nt);
  for (std::uint32_t t = 0; t < nt; ++t)
    centroid[t] = (faces[t].a + faces[t].b + faces[t].c) / 3.0;
  constexpr std::uint32_t kLeaf = 4;
  nodes_.reserve(2 * static_cast<std::size_t>(nt));
  nodes_.push_back({});
  struct Pending {
    std::uint32_t node, begin, end;
  };
  std::vector<Pending> pending{{0, 0, nt}};
  while (!pending.empty()) {
    const Pending job = pending.back();
    pending.pop_back();
    Node& node = nodes_[job.node];
    node.min = node.max = faces[order[job.begin]].a;
    Eigen::Vector3d clo = centroid[order[job.begin]], chi = clo;
    for (std::uint32_t i = job.begin; i < job.end; ++i) {
      const Triangle& f = faces[order[i]];
      node.min = node.min.cwiseMin(f.a).cwiseMin(f.b).cwiseMin(f.c);
      node.max = node.max.cwiseMax(f.a).cwiseMax(f.b).cwiseMax(f.c);
      clo = clo.cwiseMin(centroid[order[i]]);
      chi = chi.cwiseMax(centroid[order[i]]);
    }
    if (job.end - job.begin <= kLeaf) {
      node.first = job.begin;
      node.count = job.end - job.begin;
      continue;
    }
    const std::uint32_t mid = split(order, job.begin, job.end, clo, chi, faces, centroid);
    const auto children = static_cast<std::uint32_t>(nodes_.size());
    node.first = children;
    node.count = 0;
    nodes_.push_back({});
    nodes_.push_back({});
    pending.push_back({children, job.begin, mid});
    pending.push_back({children + 1, mid, job.end});
  }
  triangles_.reserve(nt);
  for (std::uint32_t t : order)
    triangles_.push_back(faces[t]);
}

MeshDistance MeshSurface::distance(const Eigen::Vector3d& p) const {
  return distance(p, std::numeric_limits<double>::infinity());
}

MeshDistance MeshSurface::distance(const Eigen::Vector3d& p, double within) const {
  // The offset of p from a triangle's nearest feature, by that feature's own formula.
  auto offset = [&](const Triangle& t, Nearest n) -> Offset {
    switch (n.feature) {
      case Feature::face: {
        const double s = t.normal.dot(p - t.a);
        return {s * t.normal, s * s};
      }
      case Feature::edge: {
        const Edge& e = edges_[t.edge[static_cast<std::size_t>(n.k)]];
        const Eigen::Vector3d w = p - e.origin;
        const Eigen::Vector3d across = w - w.dot(e.direction) * e.direction;
        return {across, across.squaredNorm()};
      }
      case Feature::vertex: {
        const Eigen::Vector3d w = p - mesh_.vertices[t.vertex[static_cast<std::size_t>(n.k)]];
        return {w, w.squaredNorm()};
      }
    }
    return {Eigen::Vector3d::Zero(), 0.0};
  };

  // Nearest box first; a box no nearer than the best triangle so far is skipped.
  double best = within * within;
  std::uint32_t best_triangle = std::numeric_limits<std::uint32_t>::max();
  Nearest best_feature;
  struct Visit {
    std::uint32_t node;
    double bound;
  };
  std::array<Visit, 128> stack;
  std::size_t depth = 0;
  stack[depth++] = {0, box_distance2(p, nodes_[0].min, nodes_[0].max)};
  while (depth > 0) {
    const Visit visit = stack[--depth];
    if (visit.bound >= best)
      continue;
    const Node& node = nodes_[visit.node];
    if (node.count > 0) {
      for (std::uint32_t i = node.first; i < node.first + node.count; ++i) {
        const Nearest n = nearest_feature(triangles_[i], p);
        const double d2 = offset(triangles_[i], n).distance2;
        if (d2 < best) {
          best = d2;
          best_triangle = i;
          best_feature = n;
        }
      }
      continue;
    }
    const Node& left = nodes_[node.first];
    const Node& right = nodes_[node.first + 1];
    const double dl = box_distance2(p, left.min, left.max);
    const double dr = box_distance2(p, right.min, right.max);
    // The nearer child on top of the stack, searched first.
    const Visit near{dl <= dr ? node.first : node.first + 1, std::min(dl, dr)};
    const Visit far{dl <= dr ? node.first + 1 : node.first, std::max(dl, dr)};
    if (far.bound < best)
      stack[depth++] = far;
    if (near.bound < best)
      stack[depth++] = near;
  }

  MeshDistance r;
  if (best_triangle == std::numeric_limits<std::uint32_t>::max()) {
    r.distance = std::numeric_limits<double>::infinity();  // nothing within `within`
    return r;
  }
  const Triangle& t = triangles_[best_triangle];
  const Offset o = offset(t, best_feature);
  if (best_feature.feature == Feature::face) {
    r.distance = t.normal.dot(p - t.a);
    r.normal = t.normal;
    return r;
  }
  const bool on_edge = best_feature.feature == Feature::edge;
  const auto k = static_cast<std::size_t>(best_feature.k);
  const Eigen::Vector3d& pseudo =
      on_edge ? edges_[t.edge[k]].pseudo_normal : vertices_[t.vertex[k]].pseudo_normal;
  const bool coplanar = on_edge ? edges_[t.edge[k]].coplanar : vertices_[t.vertex[k]].coplanar;
  r.sharp = on_edge ? edges_[t.edge[k]].sharp : vertices_[t.vertex[k]].sharp;
  const double d = o.v.norm();
  // Outside where the offset is on the pseudo-normal's side (Bærentzen & Aanæs 2005:
  // right for the nearest point of a closed, consistently oriented mesh).
  const double side = o.v.dot(pseudo) < 0.0 ? -1.0 : 1.0;
  r.distance = side * d;
  // Within one plane the face's normal; elsewhere the direction from the nearest point
  // (the distance's gradient, continuous across the regions of the features).
  r.normal =
      coplanar || d == 0.0 ? Eigen::Vector3d(pseudo.normalized()) : Eigen::Vector3d(side * o.v / d);
  return r;
}

}  // namespace grainflow::sph
