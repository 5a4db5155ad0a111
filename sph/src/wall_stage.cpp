#include "grainflow/sph/wall_stage.h"

#include <utility>

namespace grainflow::sph {

namespace {

// A dummy's rest position along axis c.
double rest(const WallPoint& q, int c) {
  return c == 0 ? q.x : q.y;
}
double rest(const WallPoint3& q, int c) {
  return c == 0 ? q.x : c == 1 ? q.y : q.z;
}

}  // namespace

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
