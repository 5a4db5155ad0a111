#include "grainflow/dic/uncertainty.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "grainflow/common/error.h"
#include "grainflow/dic/integration_matrix.h"

namespace grainflow::dic {

NoiseEstimator noise_estimator_from_name(const std::string& name) {
  if (name == "residual")
    return NoiseEstimator::residual;
  if (name == "image")
    return NoiseEstimator::image;
  throw ConfigError("unknown noise estimator '" + name + "' (choose residual or image)");
}

std::string noise_estimator_name(NoiseEstimator estimator) {
  return estimator == NoiseEstimator::image ? "image" : "residual";
}

double image_noise_level(const cv::Mat& image) {
  CV_Assert(image.type() == CV_32F);
  if (image.rows < 3 || image.cols < 3)
    return 0;
  double sum = 0;
  for (int y = 1; y + 1 < image.rows; ++y) {
    const float* up = image.ptr<float>(y - 1);
    const float* mid = image.ptr<float>(y);
    const float* down = image.ptr<float>(y + 1);
    double row = 0;
    for (int x = 1; x + 1 < image.cols; ++x) {
      const double corners = up[x - 1] + up[x + 1] + down[x - 1] + down[x + 1];
      const double edges = up[x] + down[x] + mid[x - 1] + mid[x + 1];
      row += std::abs(corners - 2.0 * edges + 4.0 * mid[x]);
    }
    sum += row;
  }
  // E|N * noise| = sqrt(2/pi) s |N|_2 with |N|_2 = 6 for this mask.
  const double pixels = static_cast<double>(image.rows - 2) * (image.cols - 2);
  return std::sqrt(M_PI / 2.0) * sum / (6.0 * pixels);
}

namespace {

// The cubic B-spline and its derivative.
double bspline3(double x) {
  x = std::abs(x);
  if (x < 1)
    return 2.0 / 3.0 - x * x + 0.5 * x * x * x;
  if (x < 2)
    return (2 - x) * (2 - x) * (2 - x) / 6.0;
  return 0;
}
double bspline3_derivative(double x) {
  const double a = std::abs(x), sign = x < 0 ? -1.0 : 1.0;
  if (a < 1)
    return sign * (-2 * a + 1.5 * a * a);
  if (a < 2)
    return -sign * 0.5 * (2 - a) * (2 - a);
  return 0;
}

// The interpolant of the unit sample at 0 is eta(x) = sqrt(3) sum_k z^|k| beta3(x - k),
// z = sqrt(3) - 2 (the inverse of the prefilter, Unser 1999, "Splines: a perfect fit for
// signal and image processing", IEEE SPM 16(6):22); white noise interpolated at offset t
// has the variance sum_j eta(j + t)^2, its derivative sum_j eta'(j)^2. |z|^25 < 1e-14.
constexpr int kReach = 25;
template <typename Basis>
double cardinal(double x, Basis basis) {
  const double z = std::sqrt(3.0) - 2.0;
  double sum = 0;
  for (int k = -kReach; k <= kReach; ++k)
    sum += std::pow(z, std::abs(k)) * basis(x - k);
  return std::sqrt(3.0) * sum;
}

template <typename Basis>
double noise_variance_at(double t, Basis basis) {
  double sum = 0;
  for (int j = -kReach - 2; j <= kReach + 2; ++j) {
    const double e = cardinal(j + t, basis);
    sum += e * e;
  }
  return sum;
}

// spline_noise_variance tabulated on [0, 1] (it is smooth: linear interpolation in 64
// steps is good to 1e-4).
constexpr int kTableSteps = 64;
const std::vector<double>& noise_variance_table() {
  static const std::vector<double> table = [] {
    std::vector<double> t(kTableSteps + 1);
    for (int i = 0; i <= kTableSteps; ++i)
      t[i] = noise_variance_at(static_cast<double>(i) / kTableSteps, bspline3);
    return t;
  }();
  return table;
}

}  // namespace

double spline_noise_variance(double t) {
  const auto& table = noise_variance_table();
  const double x = std::clamp(t, 0.0, 1.0) * kTableSteps;
  const int i = std::min(static_cast<int>(x), kTableSteps - 1);
  const double w = x - i;
  return (1 - w) * table[i] + w * table[i + 1];
}

double spline_gradient_noise_variance() {
  static const double variance = noise_variance_at(0.0, bspline3_derivative);
  return variance;
}

double target_noise_attenuation(const std::array<double, 6>& p, double centre_x,
                                double centre_y, int width, int height) {
  constexpr int samples = 4;
  double sum = 0;
  for (int r = 0; r < samples; ++r) {
    const double dy = ((r + 0.5) / samples - 0.5) * height;
    for (int c = 0; c < samples; ++c) {
      const double dx = ((c + 0.5) / samples - 0.5) * width;
      const double x = centre_x + p[0] + (1 + p[1]) * dx + p[2] * dy;
      const double y = centre_y + p[3] + p[4] * dx + (1 + p[5]) * dy;
      sum += spline_noise_variance(x - std::floor(x)) * spline_noise_variance(y - std::floor(y));
    }
  }
  return sum / (samples * samples);
}

double residual_noise_level(const std::vector<double>& residual_variance,
                            const std::vector<double>& intensity_ratio,
                            const std::vector<double>& attenuation,
                            const std::vector<unsigned char>& use) {
  std::vector<double> per_image;
  per_image.reserve(residual_variance.size());
  for (std::size_t i = 0; i < residual_variance.size(); ++i) {
    if (!use[i] || !std::isfinite(residual_variance[i]))
      continue;
    const double r = intensity_ratio[i];
    per_image.push_back(residual_variance[i] / (1.0 + r * r * attenuation[i]));
  }
  if (per_image.empty())
    return std::numeric_limits<double>::quiet_NaN();
  const auto middle = per_image.begin() + static_cast<std::ptrdiff_t>(per_image.size() / 2);
  std::nth_element(per_image.begin(), middle, per_image.end());
  return std::sqrt(*middle);
}

namespace {

// cov(p) = A^-1 M A^-1 (uncertainty.h) for an m x m Hessian `h` and the gradient-noise
// moments `d`; the u and v entries are 0 and 3 in both shape functions' orders.
template <int M>
DisplacementUncertainty uncertainty_from(const Eigen::Matrix<double, M, M>& h,
                                         const Eigen::Matrix<double, M, M>& d,
                                         double noise_reference, double noise_target,
                                         double intensity_ratio) {
  using Matrix = Eigen::Matrix<double, M, M>;
  using Vector = Eigen::Matrix<double, M, 1>;
  const double gradient_noise =
      spline_gradient_noise_variance() * noise_reference * noise_reference;
  const Matrix pattern_part = h - gradient_noise * d;
  // Cholesky: A is symmetric and, unless the noise swamps the pattern, positive definite
  // (a failed factorisation says it is not). Cheaper than a pivoting LDLT: this runs for
  // every facet.
  Eigen::LLT<Matrix> a(pattern_part);
  if (a.info() != Eigen::Success)
    a.compute(h);
  if (a.info() != Eigen::Success)
    return {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  // cov(p) = A^-1 M A^-1 with M = s^2 A + ratio^2 s_g^2 c s_f^2 D: the pattern's part of
  // the steepest-descent images times both noises, and the reference noise's gradients
  // times the target's noise (times the reference's own noise they cancel in pairs,
  // uncertainty.h).
  const double target_sq = intensity_ratio * intensity_ratio * noise_target * noise_target;
  const double noise = noise_reference * noise_reference + target_sq;
  auto variance = [&](int i) {
    const Vector column = a.solve(Vector::Unit(i));
    return noise * column(i) + target_sq * gradient_noise * column.dot(d * column);
  };
  return {std::sqrt(variance(0)), std::sqrt(variance(3))};
}

}  // namespace

DisplacementUncertainty displacement_uncertainty(const std::array<double, 36>& hessian, int width,
                                                 int height, double noise_reference,
                                                 double noise_target, double intensity_ratio) {
  using Matrix6 = Eigen::Matrix<double, 6, 6>;
  const Matrix6 h = Eigen::Map<const Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(hessian.data());
  // D: the moments 1, dx^2, dy^2 of the facet's pixels about its centre, for gx and gy
  // (the odd moments of a centred facet vanish).
  const double n = static_cast<double>(width) * height;
  const double moment_x = n * (static_cast<double>(width) * width - 1) / 12.0;
  const double moment_y = n * (static_cast<double>(height) * height - 1) / 12.0;
  Eigen::Matrix<double, 6, 1> d;
  d << n, moment_x, moment_y, n, moment_x, moment_y;
  return uncertainty_from<6>(h, Matrix6(d.asDiagonal()), noise_reference, noise_target,
                             intensity_ratio);
}

DisplacementUncertainty displacement_uncertainty_second_order(
    const std::array<double, 144>& hessian, int width, int height, double noise_reference,
    double noise_target, double intensity_ratio) {
  using Matrix12 = Eigen::Matrix<double, 12, 12>;
  const Matrix12 h =
      Eigen::Map<const Eigen::Matrix<double, 12, 12, Eigen::RowMajor>>(hessian.data());
  // D: sum over the pixels of m_i m_j for two parameters of the same gradient component,
  // m the monomials 1, dx, dy, dx^2/2, dx dy, dy^2/2 (icgn.h order); the even moments of
  // the quadratic terms do not vanish, so D is not diagonal here.
  Eigen::Matrix<double, 6, 6> block = Eigen::Matrix<double, 6, 6>::Zero();
  for (int r = 0; r < height; ++r) {
    const double dy = r - 0.5 * (height - 1);
    for (int c = 0; c < width; ++c) {
      const double dx = c - 0.5 * (width - 1);
      Eigen::Matrix<double, 6, 1> m;
      m << 1.0, dx, dy, 0.5 * dx * dx, dx * dy, 0.5 * dy * dy;
      block += m * m.transpose();
    }
  }
  // Parameter i of the 12 belongs to component i / 3 % 2 (gx: 0-2, 6-8) with monomial
  // i % 3 + 3 (i / 6).
  Matrix12 d = Matrix12::Zero();
  for (int i = 0; i < 12; ++i) {
    for (int j = 0; j < 12; ++j) {
      if ((i / 3) % 2 == (j / 3) % 2)
        d(i, j) = block(i % 3 + 3 * (i / 6), j % 3 + 3 * (j / 6));
    }
  }
  return uncertainty_from<12>(h, d, noise_reference, noise_target, intensity_ratio);
}

void apply_integration_matrix_uncertainty(std::vector<double>& sigma, const Field& field, int k,
                                          int facet_width, int facet_height) {
  check_integration_matrix_size(k);
  if (k == 1)
    return;
  const int half = k / 2;
  // The correlation of two facets' errors by their offset in grid steps: the share of the
  // window they hold in common.
  auto overlap = [](double offset, double window) {
    return std::max(0.0, 1.0 - std::abs(offset) / window);
  };
  // Two members of a block are up to k - 1 steps apart.
  const int reach = 2 * half;
  std::vector<double> rho_x(2 * reach + 1), rho_y(2 * reach + 1);
  for (int d = -reach; d <= reach; ++d) {
    rho_x[d + reach] = overlap(d * field.spacing_x, facet_width);
    rho_y[d + reach] = overlap(d * field.spacing_y, facet_height);
  }
  std::vector<double> out = sigma;
  std::vector<int> xs, ys;
  std::vector<double> members;
  for (int iy = 0; iy < field.ny; ++iy) {
    for (int ix = 0; ix < field.nx; ++ix) {
      const std::size_t i = field.index(ix, iy);
      if (!field.usable(i))
        continue;
      xs.clear();
      ys.clear();
      members.clear();
      double largest = 0;
      for (int y = std::max(0, iy - half); y <= std::min(field.ny - 1, iy + half); ++y) {
        for (int x = std::max(0, ix - half); x <= std::min(field.nx - 1, ix + half); ++x) {
          const std::size_t j = field.index(x, y);
          if (!field.usable(j))
            continue;
          xs.push_back(x);
          ys.push_back(y);
          members.push_back(sigma[j]);
          if (std::isfinite(sigma[j]))
            largest = std::max(largest, sigma[j]);
        }
      }
      if (!(largest > 0)) {
        out[i] = std::numeric_limits<double>::quiet_NaN();
        continue;
      }
      for (double& s : members) {
        if (!std::isfinite(s))
          s = largest;
      }
      double variance = 0;
      for (std::size_t a = 0; a < members.size(); ++a) {
        for (std::size_t b = 0; b < members.size(); ++b) {
          variance += rho_x[xs[a] - xs[b] + reach] * rho_y[ys[a] - ys[b] + reach] *
                      members[a] * members[b];
        }
      }
      const double m = static_cast<double>(members.size());
      out[i] = std::sqrt(variance) / m;
    }
  }
  sigma.swap(out);
}

double tracked_velocity_uncertainty(double sigma_now, double sigma_before, bool same_reference,
                                    double to_velocity) {
  return to_velocity * (same_reference ? std::hypot(sigma_now, sigma_before) : sigma_now);
}

}  // namespace grainflow::dic
