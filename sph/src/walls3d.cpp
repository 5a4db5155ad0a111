#include "grainflow/sph/walls3d.h"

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
  SurfaceDistance s;
  switch (w.shape) {
    case Wall3::Shape::plane:
      s.distance = w.normal.dot(p - w.point);
      s.normal = w.normal;
      return s;
    case Wall3::Shape::box:
      return box_distance(w, p);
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
      const MeshDistance m = w.mesh->distance(p);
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

}  // namespace grainflow::sph
