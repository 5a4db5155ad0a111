#include "grainflow/sph/walls3d.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace grainflow::sph {

namespace {

constexpr double kFar = std::numeric_limits<double>::infinity();

// The horizontal distance from the vertical axis through (cx, cz) and the unit vector
// away from it (any horizontal unit vector on the axis itself).
struct Radial {
  double r;
  Eigen::Vector3d e;
};
Radial radial(double cx, double cz, const Eigen::Vector3d& p) {
  const double dx = p.x() - cx, dz = p.z() - cz;
  const double r = std::sqrt(dx * dx + dz * dz);
  if (r == 0.0)
    return {0.0, {1.0, 0.0, 0.0}};
  return {r, {dx / r, 0.0, dz / r}};
}

SurfaceDistance box_distance(const Wall3& w, const Eigen::Vector3d& p) {
  SurfaceDistance s;
  const Eigen::Vector3d q = p.cwiseMax(w.min).cwiseMin(w.max);
  const Eigen::Vector3d out = q - p;
  const auto clamped = (out.array() != 0.0).count();
  if (clamped == 0) {
    // Inside: the nearest face.
    s.distance = kFar;
    for (int a = 0; a < 3; ++a) {
      const double lo = p[a] - w.min[a], hi = w.max[a] - p[a];
      if (lo < s.distance) {
        s.distance = lo;
        s.normal = Eigen::Vector3d::Unit(a);
      }
      if (hi < s.distance) {
        s.distance = hi;
        s.normal = -Eigen::Vector3d::Unit(a);
      }
    }
    return s;
  }
  const double d = out.norm();
  s.distance = -d;
  s.normal = out / d;
  s.edge = clamped > 1;
  return s;
}

}  // namespace

SurfaceDistance surface_distance(const Wall3& w, const Eigen::Vector3d& p) {
  return surface_distance(w, p, std::numeric_limits<double>::infinity());
}

SurfaceDistance surface_distance(const Wall3& w, const Eigen::Vector3d& p, double within) {
  SurfaceDistance s;
  switch (w.shape) {
    case Wall3::Shape::plane:
      s.distance = w.normal.dot(p - w.point);
      s.normal = w.normal;
      return s;
    case Wall3::Shape::box: {
      s = box_distance(w, p);
      if (!w.material_inside) {  // a solid block: the material around it
        s.distance = -s.distance;
        s.normal = -s.normal;
        s.edge = false;  // the dummies inside a block are nearest to one of its faces
      }
      return s;
    }
    case Wall3::Shape::cylinder: {
      if (p.y() < w.y_min || p.y() > w.y_max) {
        s.distance = kFar;
        return s;
      }
      const Radial r = radial(w.centre_x, w.centre_z, p);
      s.distance = w.material_inside ? w.radius - r.r : r.r - w.radius;
      s.normal = w.material_inside ? Eigen::Vector3d(-r.e) : r.e;
      return s;
    }
    case Wall3::Shape::cone: {
      if (p.y() < w.y_min || p.y() > w.y_max) {
        s.distance = kFar;
        return s;
      }
      // In the (r, y) half-plane the surface is the line through (radius, y_min) at
      // half_angle from the vertical; its normal towards the axis is (−cos θ, sin θ).
      const double t = w.half_angle_deg * std::numbers::pi / 180.0;
      const Radial r = radial(w.centre_x, w.centre_z, p);
      s.distance = -std::cos(t) * (r.r - w.radius) + std::sin(t) * (p.y() - w.y_min);
      s.normal = -std::cos(t) * r.e + std::sin(t) * Eigen::Vector3d::UnitY();
      return s;
    }
    case Wall3::Shape::mesh: {
      if (!w.mesh)
        throw std::logic_error("mesh wall '" + w.name + "' without its mesh");
      // The mesh's distance is positive outside its closed surface, its normal outward.
      const MeshDistance m = w.mesh->distance(p, within);
      s.distance = w.material_inside ? -m.distance : m.distance;
      s.normal = w.material_inside ? Eigen::Vector3d(-m.normal) : m.normal;
      s.edge = m.sharp;
      return s;
    }
  }
  return s;
}

std::vector<WallPoint3> make_wall_points(const Wall3& wall, int wall_index, double dx, int layers,
                                         const Box3& box) {
  const double reach = layers * dx;
  Eigen::Vector3d lo = box.min, hi = box.max;
  // The region the solid's layer can occupy, within the domain.
  const Eigen::Vector3d pad = Eigen::Vector3d::Constant(reach);
  if (wall.shape == Wall3::Shape::box) {
    lo = lo.cwiseMax(wall.min - pad);
    hi = hi.cwiseMin(wall.max + pad);
  } else if (wall.shape == Wall3::Shape::mesh) {
    if (!wall.mesh)
      throw std::logic_error("mesh wall '" + wall.name + "' without its mesh");
    lo = lo.cwiseMax(wall.mesh->min() - pad);
    hi = hi.cwiseMin(wall.mesh->max() + pad);
  } else if (wall.shape != Wall3::Shape::plane) {
    double rmax = wall.radius + reach;
    if (wall.shape == Wall3::Shape::cone)
      rmax += (wall.y_max - wall.y_min) * std::tan(wall.half_angle_deg * std::numbers::pi / 180.0);
    lo = lo.cwiseMax(Eigen::Vector3d(wall.centre_x - rmax, wall.y_min - reach, wall.centre_z - rmax));
    hi = hi.cwiseMin(Eigen::Vector3d(wall.centre_x + rmax, wall.y_max + reach, wall.centre_z + rmax));
  }
  std::vector<WallPoint3> points;
  auto first = [&](double v) { return static_cast<long>(std::ceil(v / dx - 0.5)); };
  auto last = [&](double v) { return static_cast<long>(std::floor(v / dx - 0.5)); };
  for (long k = first(lo.z()); k <= last(hi.z()); ++k)
    for (long j = first(lo.y()); j <= last(hi.y()); ++j)
      for (long i = first(lo.x()); i <= last(hi.x()); ++i) {
        const Eigen::Vector3d p((static_cast<double>(i) + 0.5) * dx,
                                (static_cast<double>(j) + 0.5) * dx,
                                (static_cast<double>(k) + 0.5) * dx);
        const SurfaceDistance s = surface_distance(wall, p);
        if (!(s.distance < 0.0 && s.distance > -reach))
          continue;
        points.push_back({p.x(), p.y(), p.z(), s.normal.x(), s.normal.y(), s.normal.z(),
                          wall_index, s.edge});
      }
  return points;
}

namespace {

using Trace = std::vector<Eigen::Vector2d>;

// The part of the segment a–b inside the rectangle [lo, hi] (Liang & Barsky 1984); false
// where none is.
bool clip_segment(Eigen::Vector2d& a, Eigen::Vector2d& b, const Eigen::Vector2d& lo,
                  const Eigen::Vector2d& hi) {
  double t0 = 0.0, t1 = 1.0;
  const Eigen::Vector2d d = b - a;
  for (int axis = 0; axis < 2; ++axis)
    for (const auto& [p, q] : {std::pair{-d[axis], a[axis] - lo[axis]},
                               std::pair{d[axis], hi[axis] - a[axis]}}) {
      if (p == 0.0) {
        if (q < 0.0)
          return false;
        continue;
      }
      const double r = q / p;
      if (p < 0.0)
        t0 = std::max(t0, r);
      else
        t1 = std::min(t1, r);
    }
  if (t0 > t1)
    return false;
  const Eigen::Vector2d a0 = a;
  a = a0 + t0 * d;
  b = a0 + t1 * d;
  return true;
}

// A polyline clipped to the rectangle: the pieces inside it.
void add_clipped(const Trace& line, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi,
                 std::vector<Trace>& out) {
  Trace piece;
  for (std::size_t k = 0; k + 1 < line.size(); ++k) {
    Eigen::Vector2d a = line[k], b = line[k + 1];
    if (!clip_segment(a, b, lo, hi)) {
      if (piece.size() > 1)
        out.push_back(std::move(piece));
      piece.clear();
      continue;
    }
    if (piece.empty() || (piece.back() - a).norm() > 0.0) {
      if (piece.size() > 1)
        out.push_back(piece);
      piece = {a};
    }
    piece.push_back(b);
  }
  if (piece.size() > 1)
    out.push_back(std::move(piece));
}

}  // namespace

namespace {

// A convex polygon (in order) as a fan of triangles.
void add_polygon(const std::vector<Eigen::Vector3d>& polygon, TriangleSurface& out) {
  if (polygon.size() < 3)
    return;
  const auto base = static_cast<std::uint32_t>(out.vertices.size());
  out.vertices.insert(out.vertices.end(), polygon.begin(), polygon.end());
  for (std::uint32_t k = 1; k + 1 < polygon.size(); ++k)
    out.triangles.push_back({base, base + k, base + k + 1});
}

// The polygon where the plane through `point` with unit `normal` cuts the box: the
// crossings of the box's twelve edges, ordered by angle about their centroid.
std::vector<Eigen::Vector3d> plane_in_box(const Eigen::Vector3d& point, const Eigen::Vector3d& normal,
                                          const Box3& box) {
  std::vector<Eigen::Vector3d> hits;
  auto corner = [&](int c) {
    return Eigen::Vector3d((c & 1) ? box.max.x() : box.min.x(), (c & 2) ? box.max.y() : box.min.y(),
                           (c & 4) ? box.max.z() : box.min.z());
  };
  for (int a = 0; a < 8; ++a)
    for (int bit : {1, 2, 4}) {
      if (a & bit)
        continue;
      const Eigen::Vector3d p = corner(a), q = corner(a | bit);
      const double dp = normal.dot(p - point), dq = normal.dot(q - point);
      if ((dp < 0.0) == (dq < 0.0) && dp != 0.0)
        continue;
      if (dp == dq)
        continue;  // the edge lies in the plane; its ends are other edges' crossings
      hits.push_back(p + (dp / (dp - dq)) * (q - p));
    }
  if (hits.size() < 3)
    return {};
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& h : hits)
    centre += h;
  centre /= static_cast<double>(hits.size());
  const Eigen::Vector3d u = (hits[0] - centre).normalized(), v = normal.cross(u);
  std::sort(hits.begin(), hits.end(), [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::atan2((a - centre).dot(v), (a - centre).dot(u)) <
           std::atan2((b - centre).dot(v), (b - centre).dot(u));
  });
  // Crossings at a corner of the box come once from each of its edges.
  std::vector<Eigen::Vector3d> polygon;
  for (const auto& h : hits)
    if (polygon.empty() || (h - polygon.back()).norm() > 1e-12)
      polygon.push_back(h);
  if (polygon.size() > 1 && (polygon.front() - polygon.back()).norm() <= 1e-12)
    polygon.pop_back();
  return polygon;
}

}  // namespace

TriangleSurface wall_surface(const Wall3& w, const Box3& box, int segments) {
  TriangleSurface out;
  switch (w.shape) {
    case Wall3::Shape::plane:
      add_polygon(plane_in_box(w.point, w.normal, box), out);
      break;
    case Wall3::Shape::box: {
      const Eigen::Vector3d lo = w.min.cwiseMax(box.min), hi = w.max.cwiseMin(box.max);
      for (int a = 0; a < 3; ++a)
        for (double side : {w.min[a], w.max[a]}) {
          if (side < box.min[a] || side > box.max[a])
            continue;  // the face lies outside the domain (an open top)
          const int b = (a + 1) % 3, c = (a + 2) % 3;
          if (!(lo[b] < hi[b] && lo[c] < hi[c]))
            continue;
          std::vector<Eigen::Vector3d> face(4, Eigen::Vector3d::Zero());
          const double bs[] = {lo[b], hi[b], hi[b], lo[b]}, cs[] = {lo[c], lo[c], hi[c], hi[c]};
          for (int k = 0; k < 4; ++k) {
            face[k][a] = side;
            face[k][b] = bs[k];
            face[k][c] = cs[k];
          }
          add_polygon(face, out);
        }
      break;
    }
    case Wall3::Shape::cylinder:
    case Wall3::Shape::cone: {
      const double y0 = std::max(w.y_min, box.min.y()), y1 = std::min(w.y_max, box.max.y());
      if (!(y0 < y1))
        break;
      const double tan_t = w.shape == Wall3::Shape::cone
                               ? std::tan(w.half_angle_deg * std::numbers::pi / 180.0)
                               : 0.0;
      const double r0 = w.radius + (y0 - w.y_min) * tan_t, r1 = w.radius + (y1 - w.y_min) * tan_t;
      const int n = std::max(segments, 3);
      const auto base = static_cast<std::uint32_t>(out.vertices.size());
      for (int k = 0; k < n; ++k) {
        const double phi = 2.0 * std::numbers::pi * k / n;
        const double c = std::cos(phi), s = std::sin(phi);
        out.vertices.emplace_back(w.centre_x + r0 * c, y0, w.centre_z + r0 * s);
        out.vertices.emplace_back(w.centre_x + r1 * c, y1, w.centre_z + r1 * s);
      }
      for (int k = 0; k < n; ++k) {
        const std::uint32_t a = base + 2 * static_cast<std::uint32_t>(k);
        const std::uint32_t b = base + 2 * static_cast<std::uint32_t>((k + 1) % n);
        out.triangles.push_back({a, b, a + 1});
        out.triangles.push_back({b, b + 1, a + 1});
      }
      break;
    }
    case Wall3::Shape::mesh: {
      if (!w.mesh)
        break;
      // The mesh's own triangles whose boxes meet the domain.
      const TriangleMesh& m = w.mesh->mesh();
      out.vertices = m.vertices;
      for (const auto& t : m.triangles) {
        const Eigen::Vector3d a = m.vertices[t[0]], b = m.vertices[t[1]], c = m.vertices[t[2]];
        const Eigen::Vector3d lo = a.cwiseMin(b).cwiseMin(c), hi = a.cwiseMax(b).cwiseMax(c);
        if ((lo.array() <= box.max.array()).all() && (hi.array() >= box.min.array()).all())
          out.triangles.push_back(t);
      }
      break;
    }
  }
  return out;
}

std::vector<std::vector<Eigen::Vector2d>> section_traces(const Wall3& w, const Eigen::Vector3d& d,
                                                         double z0, const Box3& box,
                                                         int samples) {
  std::vector<Trace> out;
  // In the wall's rest frame; the traces are shifted by d at the end.
  const double z = z0 - d.z();
  const Eigen::Vector2d shift(d.x(), d.y());
  const Eigen::Vector2d lo = box.min.head<2>() - shift, hi = box.max.head<2>() - shift;
  const double far = 2.0 * ((hi - lo).norm() + 1.0);
  switch (w.shape) {
    case Wall3::Shape::plane: {
      // n_x x + n_y y = n·point − n_z z: a line along (−n_y, n_x).
      const Eigen::Vector2d n(w.normal.x(), w.normal.y());
      if (n.norm() < 1e-12)
        break;
      const double c = w.normal.dot(w.point) - w.normal.z() * z;
      const Eigen::Vector2d foot = c / n.squaredNorm() * n, t(-n.y(), n.x());
      const Eigen::Vector2d u = t.normalized();
      add_clipped({foot - far * u, foot + far * u}, lo, hi, out);
      break;
    }
    case Wall3::Shape::box:
      if (z < w.min.z() || z > w.max.z())
        break;
      add_clipped({{w.min.x(), w.min.y()},
                   {w.max.x(), w.min.y()},
                   {w.max.x(), w.max.y()},
                   {w.min.x(), w.max.y()},
                   {w.min.x(), w.min.y()}},
                  lo, hi, out);
      break;
    case Wall3::Shape::cylinder:
    case Wall3::Shape::cone: {
      // Radius at height y; the surface meets the plane where it exceeds |z − centre_z|.
      const double off = std::abs(z - w.centre_z);
      const double tan_t = w.shape == Wall3::Shape::cone
                               ? std::tan(w.half_angle_deg * std::numbers::pi / 180.0)
                               : 0.0;
      const int n = w.shape == Wall3::Shape::cone ? std::max(samples, 2) : 2;
      for (double side : {-1.0, 1.0}) {
        Trace line;
        for (int k = 0; k < n; ++k) {
          const double y = w.y_min + (w.y_max - w.y_min) * k / (n - 1);
          const double r = w.radius + (y - w.y_min) * tan_t;
          if (r <= off) {
            if (line.size() > 1)
              add_clipped(line, lo, hi, out);
            line.clear();
            continue;
          }
          line.emplace_back(w.centre_x + side * std::sqrt(r * r - off * off), y);
        }
        if (line.size() > 1)
          add_clipped(line, lo, hi, out);
      }
      break;
    }
    case Wall3::Shape::mesh: {
      if (!w.mesh)
        break;
      // Each triangle the plane crosses gives a segment between the crossings of its two
      // edges whose ends lie on either side (a vertex on the plane counts as above it).
      const TriangleMesh& m = w.mesh->mesh();
      for (const auto& t : m.triangles) {
        Trace segment;
        for (int k = 0; k < 3; ++k) {
          const Eigen::Vector3d& a = m.vertices[t[static_cast<std::size_t>(k)]];
          const Eigen::Vector3d& b = m.vertices[t[static_cast<std::size_t>((k + 1) % 3)]];
          const double da = a.z() - z, db = b.z() - z;
          if ((da >= 0.0) == (db >= 0.0))
            continue;
          const Eigen::Vector3d q = a + (da / (da - db)) * (b - a);
          segment.emplace_back(q.x(), q.y());
        }
        if (segment.size() == 2)
          add_clipped(segment, lo, hi, out);
      }
      break;
    }
  }
  for (Trace& line : out)
    for (Eigen::Vector2d& q : line)
      q += shift;
  return out;
}

}  // namespace grainflow::sph
