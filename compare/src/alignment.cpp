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

double flip(const Alignment& a, double y) {
  return a.y_up ? -y : y;
}

void require_finite(double value, const char* what) {
  if (!std::isfinite(value))
    throw ConfigError(std::string("alignment ") + what + " must be a finite number, not " +
                      std::to_string(value));
}
}  // namespace

void set_scale(Alignment& a, double metres_per_px) {
  a.scale_x = metres_per_px;
  a.scale_y = metres_per_px;
}

double mean_scale(const Alignment& a) {
  // Exactly the scale for a similarity, so that its vectors see factors of exactly 1.
  return a.scale_x == a.scale_y ? a.scale_x : std::sqrt(a.scale_x * a.scale_y);
}

bool is_similarity(const Alignment& a) {
  return a.scale_x == a.scale_y && a.shear == 0;
}

void validate(const Alignment& a) {
  for (const double s : {a.scale_x, a.scale_y}) {
    if (!(s > 0) || !std::isfinite(s)) {
      throw ConfigError("alignment scale must be a positive number of m/px, not " +
                        std::to_string(s));
    }
  }
  require_finite(a.shear, "shear");
  require_finite(a.rotation_deg, "rotation");
  require_finite(a.origin_x, "origin");
  require_finite(a.origin_y, "origin");
  require_finite(a.time_offset, "time offset");
  if (!(a.time_rate > 0) || !std::isfinite(a.time_rate)) {
    throw ConfigError(
        "alignment time rate must be a positive number of simulation seconds "
        "per stage second, not " +
        std::to_string(a.time_rate));
  }
}

// The factors below are exactly 1 and 0 for a similarity, so that its results are the
// bits of the plain rotation and flip.
std::array<double, 2> sim_vector_to_image(const Alignment& a, double vx, double vy) {
  const double s = mean_scale(a), fy = flip(a, vy);
  return rotate_on_screen(a.rotation_deg, vx * (s / a.scale_x) + a.shear * fy * (s / a.scale_y),
                          fy * (s / a.scale_y));
}

std::array<double, 2> image_vector_to_sim(const Alignment& a, double vx, double vy) {
  const double s = mean_scale(a);
  const auto r = rotate_on_screen(-a.rotation_deg, vx, vy);
  return {(r[0] - a.shear * r[1]) * (a.scale_x / s), flip(a, r[1] * (a.scale_y / s))};
}

std::array<double, 2> sim_vector_to_pixels(const Alignment& a, double vx, double vy) {
  const double fy = flip(a, vy) / a.scale_y;
  return rotate_on_screen(a.rotation_deg, vx / a.scale_x + a.shear * fy, fy);
}

std::array<double, 2> sim_to_pixel(const Alignment& a, double X, double Y) {
  const auto d = sim_vector_to_pixels(a, X, Y);
  return {a.origin_x + d[0], a.origin_y + d[1]};
}

std::array<double, 2> pixel_to_sim(const Alignment& a, double x, double y) {
  const auto r = rotate_on_screen(-a.rotation_deg, x - a.origin_x, y - a.origin_y);
  return {(r[0] - a.shear * r[1]) * a.scale_x, flip(a, r[1] * a.scale_y)};
}

namespace {

void add_residuals(const std::vector<ControlPoint>& points, Registration& reg) {
  double sum = 0;
  for (const ControlPoint& q : points) {
    const auto p = sim_to_pixel(reg.alignment, q.X, q.Y);
    const double e = std::hypot(p[0] - q.x, p[1] - q.y);
    sum += e * e;
    reg.max_residual = std::max(reg.max_residual, e);
  }
  reg.rms_residual = std::sqrt(sum / static_cast<double>(points.size()));
}

Registration fit_similarity(const std::vector<ControlPoint>& points, bool up) {
  const std::size_t n = points.size();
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
  set_scale(reg.alignment, 1.0 / std::hypot(a, b));
  reg.alignment.rotation_deg = std::atan2(b, a) * 180.0 / std::numbers::pi;
  reg.alignment.origin_x = c(2);
  reg.alignment.origin_y = c(3);
  reg.alignment.y_up = up;
  add_residuals(points, reg);
  return reg;
}

Registration fit_affine(const std::vector<ControlPoint>& points, std::optional<bool> y_up) {
  const std::size_t n = points.size();
  // Centred simulation positions: their spread says whether they span the plane, in a
  // test that does not depend on where the simulation's origin lies.
  double mx = 0, my = 0;
  for (const ControlPoint& q : points) {
    mx += q.X;
    my += q.Y;
  }
  mx /= static_cast<double>(n);
  my /= static_cast<double>(n);
  Eigen::MatrixXd m(n, 3);
  Eigen::MatrixXd rhs(n, 2);
  for (std::size_t k = 0; k < n; ++k) {
    const auto r = static_cast<Eigen::Index>(k);
    m.row(r) << points[k].X - mx, points[k].Y - my, 1.0;
    rhs.row(r) << points[k].x, points[k].y;
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> spread(m.leftCols(2));
  const Eigen::Vector2d sigma = spread.singularValues();
  if (!(sigma(1) > 1e-9 * sigma(0))) {
    throw InputError(
        "the control points do not fix an affine mapping: their simulation positions lie "
        "on one line (give three or more not on a line, or the similarity model)");
  }
  const Eigen::MatrixXd c = m.colPivHouseholderQr().solve(rhs);  // rows: X, Y, 1
  Eigen::Matrix2d A;
  A << c(0, 0), c(1, 0), c(0, 1), c(1, 1);
  const bool up = A.determinant() < 0;  // image y points down: y up reverses the hand
  if (y_up && *y_up != up) {
    throw InputError(std::string("the control points show the simulation's y ") +
                     (up ? "up" : "down") + " in the image, not " + (*y_up ? "up" : "down"));
  }
  // A F = Q U: Q the rotation on screen, U = [1/scale_x shear/scale_y; 0 1/scale_y].
  Eigen::Matrix2d B = A;
  if (up)
    B.col(1) = -B.col(1);
  const double u00 = B.col(0).norm();
  const Eigen::Vector2d q0 = B.col(0) / u00;
  const double u01 = q0.dot(B.col(1));
  const double u11 = q0(0) * B(1, 1) - q0(1) * B(0, 1);
  Registration reg;
  reg.alignment.scale_x = 1.0 / u00;
  reg.alignment.scale_y = 1.0 / u11;
  reg.alignment.shear = u01 / u11;
  reg.alignment.rotation_deg = std::atan2(-q0(1), q0(0)) * 180.0 / std::numbers::pi;
  reg.alignment.y_up = up;
  // The origin: where (0, 0) lands, from the fit's value at the centre.
  reg.alignment.origin_x = c(2, 0) - (A(0, 0) * mx + A(0, 1) * my);
  reg.alignment.origin_y = c(2, 1) - (A(1, 0) * mx + A(1, 1) * my);
  add_residuals(points, reg);
  return reg;
}

}  // namespace

Registration register_control_points(const std::vector<ControlPoint>& points,
                                     std::optional<bool> y_up, RegistrationModel model) {
  const std::size_t n = points.size();
  if (n < 3) {
    throw InputError("alignment from control points needs at least 3 points, not " +
                     std::to_string(n) + " (with 2 the fit has no residual to check it by)");
  }
  for (const ControlPoint& q : points) {
    if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.X) || !std::isfinite(q.Y))
      throw InputError("a control point is not finite");
  }
  if (model == RegistrationModel::affine)
    return fit_affine(points, y_up);
  if (y_up)
    return fit_similarity(points, *y_up);
  const Registration up = fit_similarity(points, true), down = fit_similarity(points, false);
  return up.rms_residual <= down.rms_residual ? up : down;
}

}  // namespace grainflow::compare
