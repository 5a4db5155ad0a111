#include "grainflow/sph/wall_stage.h"

#include <cmath>
#include <utility>

#include "grainflow/sph/cell_list.h"

namespace grainflow::sph {

namespace {

// A dummy's rest position along axis c.
double rest(const WallPoint& q, int c) {
  return c == 0 ? q.x : q.y;
}
double rest(const WallPoint3& q, int c) {
  return c == 0 ? q.x : c == 1 ? q.y : q.z;
}
double normal_z(const WallPoint&) {
  return 0.0;
}
double normal_z(const WallPoint3& q) {
  return q.nz;
}

// The dummy's distance behind its wall's surface.
double depth(const Wall& wall, const WallPoint& q) {
  return polyline_proximity(wall.points, {q.x, q.y}).distance;
}
double depth(const Wall3& wall, const WallPoint3& q) {
  return std::abs(surface_distance(wall, {q.x, q.y, q.z}).distance);
}

}  // namespace

template <int D>
void WallStage<D>::compute_coverage(const std::vector<WallType>& walls, const Kernel& kernel,
                                    double dx, int layers) {
  const std::size_t n = points.size();
  const double support = kernel.support();
  cover_full.assign(n, 0.0);
  cover_fixed.assign(n, 0.0);
  fades.assign(n, 1);
  const auto changes = [](const WallType& w) {
    return w.motion.moves() || std::isfinite(w.removed_at);
  };
  std::conditional_t<D == 2, CellList, CellList3> cells;
  if constexpr (D == 2)
    cells.build(x[0].data(), x[1].data(), n, support);
  else
    cells.build(x[0].data(), x[1].data(), x[2].data(), n, support);
  const int reach = layers + 1;
  for (std::size_t k = 0; k < n; ++k) {
    const Point& wp = points[k];
    if (changes(walls[static_cast<std::size_t>(wp.wall)]))
      fades[k] = 0;
    const double d = depth(walls[static_cast<std::size_t>(wp.wall)], wp);
    double full = 0.0;
    if constexpr (D == 2) {
      for (int j = 0; j <= reach; ++j)
        for (int i = -reach; i <= reach; ++i)
          full += kernel_value(kernel, std::hypot(i * dx, d + (j + 0.5) * dx));
    } else {
      for (int l = 0; l <= reach; ++l)
        for (int j = -reach; j <= reach; ++j)
          for (int i = -reach; i <= reach; ++i)
            full += kernel_value(kernel, std::sqrt((i * i + j * j) * dx * dx +
                                                   (d + (l + 0.5) * dx) * (d + (l + 0.5) * dx)));
    }
    cover_full[k] = full;
    double fixed = 0.0;
    const auto visit = [&](std::uint32_t q) {
      const Point& o = points[q];
      if (q == k)
        return;
      double along = 0.0, r2 = 0.0;
      for (int c = 0; c < D; ++c) {
        const double e = rest(o, c) - rest(wp, c);
        along += e * (c == 0 ? wp.nx : c == 1 ? wp.ny : normal_z(wp));
        r2 += e * e;
      }
      // hypot in 2-D: the sums of the plane-strain runs measured with it.
      const double r =
          D == 2 ? std::hypot(rest(o, 0) - rest(wp, 0), rest(o, 1) - rest(wp, 1)) : std::sqrt(r2);
      if (!(r < support))
        return;
      if (changes(walls[static_cast<std::size_t>(o.wall)]))
        fades[k] = 0;
      if (along > d)
        fixed += kernel_value(kernel, r);
    };
    if constexpr (D == 2)
      cells.for_each_candidate(wp.x, wp.y, visit);
    else
      cells.for_each_candidate(wp.x, wp.y, wp.z, visit);
    cover_fixed[k] = fixed;
  }
}

template <int D>
void WallStage<D>::assign(std::vector<Point> rest_points, double rho0) {
  points = std::move(rest_points);
  const std::size_t n = points.size();
  for (int c = 0; c < D; ++c) {
    x[c].resize(n);
    for (std::size_t k = 0; k < n; ++k)
      x[c][k] = rest(points[k], c);
    v[c].assign(n, 0.0);
  }
  for (std::vector<double>& component : s)
    component.assign(n, 0.0);
  rho.assign(n, rho0);
  placed_ = false;
}

template <int D>
bool WallStage<D>::place(const std::vector<WallType>& walls, double time) {
  const std::size_t nwalls = walls.size();
  wall_d.resize(nwalls, Vector::Zero());
  wall_v.resize(nwalls, Vector::Zero());
  wall_a.resize(nwalls, Vector::Zero());
  bool moving = false;
  for (std::size_t w = 0; w < nwalls; ++w) {
    const BasicWallMotion<Vector>& m = walls[w].motion;
    if (!m.moves())
      continue;
    moving = true;
    wall_d[w] = wall_displacement(m, time);
    wall_v[w] = wall_velocity(m, time);
    wall_a[w] = wall_acceleration(m, time);
  }
  // Fixed walls' points stay where assign() put them.
  if (moving)
    for (std::size_t k = 0; k < points.size(); ++k) {
      const Vector& d = wall_d[static_cast<std::size_t>(points[k].wall)];
      for (int c = 0; c < D; ++c)
        x[c][k] = rest(points[k], c) + d[c];
    }
  std::vector<std::uint8_t> now(nwalls);
  for (std::size_t w = 0; w < nwalls; ++w)
    now[w] = time < walls[w].removed_at ? 1 : 0;
  const bool changed = !placed_ || now != present;
  present = std::move(now);
  placed_ = true;
  return changed;
}

template struct WallStage<2>;
template struct WallStage<3>;

}  // namespace grainflow::sph
