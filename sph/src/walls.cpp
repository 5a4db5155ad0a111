#include "grainflow/sph/walls.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace grainflow::sph {

namespace {

struct PassProfile {
  double t_acc, t_cruise, v_peak, accel, total;
};

PassProfile profile(const MotionPass& pass) {
  const double d = std::abs(pass.distance), a = pass.acceleration;
  double v = pass.speed, t_acc = v / a;
  double t_cruise = 0.0;
  if (v * t_acc > d) {  // triangular: the speed is never reached
    v = std::sqrt(a * d);
    t_acc = v / a;
  } else {
    t_cruise = (d - v * t_acc) / v;
  }
  return {t_acc, t_cruise, v, a, 2.0 * t_acc + t_cruise};
}

// Distance, speed and acceleration along the pass at local time tau (all unsigned).
void evaluate(const MotionPass& pass, double tau, double& s, double& v, double& a) {
  const PassProfile pr = profile(pass);
  const double d = std::abs(pass.distance);
  if (tau <= 0.0) {
    s = v = a = 0.0;
  } else if (tau < pr.t_acc) {
    s = 0.5 * pr.accel * tau * tau;
    v = pr.accel * tau;
    a = pr.accel;
  } else if (tau < pr.t_acc + pr.t_cruise) {
    s = 0.5 * pr.accel * pr.t_acc * pr.t_acc + pr.v_peak * (tau - pr.t_acc);
    v = pr.v_peak;
    a = 0.0;
  } else if (tau < pr.total) {
    const double rest = pr.total - tau;
    s = d - 0.5 * pr.accel * rest * rest;
    v = pr.accel * rest;
    a = -pr.accel;
  } else {
    s = d;
    v = a = 0.0;
  }
}

template <int Which>
double motion_sum(const std::vector<MotionPass>& passes, double t) {
  double total = 0.0;
  for (const MotionPass& pass : passes) {
    double s = 0.0, v = 0.0, a = 0.0;
    evaluate(pass, t - pass.start_time, s, v, a);
    const double sign = pass.distance < 0.0 ? -1.0 : 1.0;
    total += sign * (Which == 0 ? s : Which == 1 ? v : a);
  }
  return total;
}

Eigen::Vector2d left_normal(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d t = (b - a).normalized();
  return {-t.y(), t.x()};
}

}  // namespace

double pass_duration(const MotionPass& pass) {
  return profile(pass).total;
}

double motion_travel(const std::vector<MotionPass>& passes, double t) {
  return motion_sum<0>(passes, t);
}
double motion_speed(const std::vector<MotionPass>& passes, double t) {
  return motion_sum<1>(passes, t);
}
double motion_acceleration(const std::vector<MotionPass>& passes, double t) {
  return motion_sum<2>(passes, t);
}

PolylineProximity polyline_proximity(const std::vector<Eigen::Vector2d>& pts,
                                     const Eigen::Vector2d& p) {
  PolylineProximity best;
  best.distance = std::numeric_limits<double>::infinity();
  std::size_t best_seg = 0;
  double best_u = 0.0;
  for (std::size_t k = 0; k + 1 < pts.size(); ++k) {
    const Eigen::Vector2d t = pts[k + 1] - pts[k];
    const double len2 = t.squaredNorm();
    const double u = len2 > 0.0 ? std::clamp((p - pts[k]).dot(t) / len2, 0.0, 1.0) : 0.0;
    const Eigen::Vector2d c = pts[k] + u * t;
    const double dist = (p - c).norm();
    if (dist < best.distance) {
      best.distance = dist;
      best.closest = c;
      best_seg = k;
      best_u = u;
    }
  }
  const std::size_t last = pts.size() - 1;
  // Which vertex (if any) is the nearest point.
  std::size_t vertex = last + 1;
  if (best_u <= 0.0)
    vertex = best_seg;
  if (best_u >= 1.0)
    vertex = best_seg + 1;
  if (vertex > last) {
    best.normal = left_normal(pts[best_seg], pts[best_seg + 1]);
    best.covered = true;
  } else if (vertex == 0 || vertex == last) {
    best.normal = vertex == 0 ? left_normal(pts[0], pts[1]) : left_normal(pts[last - 1], pts[last]);
    best.covered = false;
  } else {
    best.normal =
        (left_normal(pts[vertex - 1], pts[vertex]) + left_normal(pts[vertex], pts[vertex + 1]))
            .normalized();
    best.covered = true;
    best.vertex = true;
  }
  best.material_side = (p - best.closest).dot(best.normal) >= 0.0;
  return best;
}

std::vector<WallPoint> make_wall_points(const Wall& wall, int wall_index, double dx, int layers) {
  std::vector<WallPoint> out;
  if (wall.points.size() < 2)
    return out;
  const double thickness = layers * dx;
  Eigen::Vector2d lo = wall.points[0], hi = wall.points[0];
  for (const auto& q : wall.points) {
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  const Eigen::Vector2d anchor = wall.points[0] + Eigen::Vector2d(0.5 * dx, 0.5 * dx);
  const auto i0 = static_cast<long>(std::floor((lo.x() - thickness - anchor.x()) / dx));
  const auto i1 = static_cast<long>(std::ceil((hi.x() + thickness - anchor.x()) / dx));
  const auto j0 = static_cast<long>(std::floor((lo.y() - thickness - anchor.y()) / dx));
  const auto j1 = static_cast<long>(std::ceil((hi.y() + thickness - anchor.y()) / dx));
  for (long j = j0; j <= j1; ++j) {
    for (long i = i0; i <= i1; ++i) {
      const Eigen::Vector2d q =
          anchor + Eigen::Vector2d(static_cast<double>(i) * dx, static_cast<double>(j) * dx);
      const PolylineProximity pr = polyline_proximity(wall.points, q);
      if (!pr.covered || pr.material_side || pr.distance >= thickness || pr.distance < 1e-9 * dx)
        continue;
      out.push_back({q.x(), q.y(), pr.normal.x(), pr.normal.y(), wall_index, pr.vertex});
    }
  }
  return out;
}

}  // namespace grainflow::sph
