#include "grainflow/compare/alignment.h"

#include <Eigen/Dense>
#include <cmath>
#include <numbers>
#include <string>

#include "grainflow/common/error.h"

namespace grainflow::compare {
namespace {
// Rotation counter-clockwise on screen: the image y axis points down, so the screen
// rotation by +a is the mathematical rotation by -a in image coordinates.
std::array<double, 2> rotate_on_screen(double a_deg, double x, double y) {
  const double a = a_deg * std::numbers::pi / 180.0;
  const double c = std::cos(a), s = std::sin(a);
  return {c * x + s * y, -s * x + c * y};
}
}  // namespace

void validate(const Alignment& a) {
  if (!(a.scale > 0) || !std::isfinite(a.scale)) {
    throw ConfigError("alignment scale must be a positive number of m/px, not " +
                      std::to_string(a.scale));
  }
}

std::array<double, 2> sim_vector_to_image(const Alignment& a, double vx, double vy) {
  return rotate_on_screen(a.rotation_deg, vx, a.y_up ? -vy : vy);
}

std::array<double, 2> image_vector_to_sim(const Alignment& a, double vx, double vy) {
  const auto r = rotate_on_screen(-a.rotation_deg, vx, vy);
  return {r[0], a.y_up ? -r[1] : r[1]};
}

std::array<double, 2> sim_to_pixel(const Alignment& a, double X, double Y) {
  const auto d = sim_vector_to_image(a, X / a.scale, Y / a.scale);
  return {a.origin_x + d[0], a.origin_y + d[1]};
}

std::array<double, 2> pixel_to_sim(const Alignment& a, double x, double y) {
  const auto d = image_vector_to_sim(a, x - a.origin_x, y - a.origin_y);
  return {d[0] * a.scale, d[1] * a.scale};
}

Registration register_control_points(const std::vector<ControlPoint>& points,
                                     std::optional<bool> y_up) {
  const std::size_t n = points.size();
  if (n < 3) {
    throw InputError("alignment from control points needs at least 3 points, not " +
                     std::to_string(n) + " (with 2 the fit has no residual to check it by)");
  }
  for (const ControlPoint& q : points) {
    if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.X) || !std::isfinite(q.Y))
      throw InputError("a control point is not finite");
  }
  const auto fit = [&](bool up) {
    Eigen::MatrixXd m(2 * n, 4);
    Eigen::VectorXd rhs(2 * n);
    for (std::size_t k = 0; k < n; ++k) {
      const double qx = points[k].X, qy = up ? -points[k].Y : points[k].Y;
      const auto r = static_cast<Eigen::Index>(2 * k);
      m.row(r) << qx, qy, 1.0, 0.0;
      m.row(r + 1) << qy, -qx, 0.0, 1.0;
      rhs(r) = points[k].x;
      rhs(r + 1) = points[k].y;
    }
    const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(m);
    if (qr.rank() < 4) {
      throw InputError(
          "the control points do not fix a mapping: their simulation positions "
          "coincide");
    }
    const Eigen::Vector4d c = qr.solve(rhs);
    Registration reg;
    const double a = c(0), b = c(1);
    reg.alignment.scale = 1.0 / std::hypot(a, b);
    reg.alignment.rotation_deg = std::atan2(b, a) * 180.0 / std::numbers::pi;
    reg.alignment.origin_x = c(2);
    reg.alignment.origin_y = c(3);
    reg.alignment.y_up = up;
    double sum = 0;
    for (const ControlPoint& q : points) {
      const auto p = sim_to_pixel(reg.alignment, q.X, q.Y);
      const double e = std::hypot(p[0] - q.x, p[1] - q.y);
      sum += e * e;
      reg.max_residual = std::max(reg.max_residual, e);
    }
    reg.rms_residual = std::sqrt(sum / static_cast<double>(n));
    return reg;
  };
  if (y_up)
    return fit(*y_up);
  const Registration up = fit(true), down = fit(false);
  return up.rms_residual <= down.rms_residual ? up : down;
}

}  // namespace grainflow::compare
