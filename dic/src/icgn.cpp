#include "grainflow/dic/icgn.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

namespace grainflow::dic {

namespace {

using Matrix6 = Eigen::Matrix<double, 6, 6>;
using Vector6 = Eigen::Matrix<double, 6, 1>;

Eigen::Matrix3d warp_matrix(const std::array<double, 6>& p) {
  Eigen::Matrix3d m;
  m << 1.0 + p[1], p[2], p[0], p[4], 1.0 + p[5], p[3], 0.0, 0.0, 1.0;
  return m;
}

std::array<double, 6> warp_parameters(const Eigen::Matrix3d& m) {
  return {m(0, 2), m(0, 0) - 1.0, m(0, 1), m(1, 2), m(1, 0), m(1, 1) - 1.0};
}

// Bicubic B-spline value from the padded coefficient array (bspline.h), inlined here
// because it runs for every pixel of every facet in every iteration.
// (x, y) > -1 (the callers check the bounds first), so truncating x + 1 is the floor,
// without a call to floor() for every pixel of every iteration.
inline float spline_value(const cv::Mat& coeff, double x, double y) {
  const int fx = static_cast<int>(x + 1.0) - 1, fy = static_cast<int>(y + 1.0) - 1;
  const float t = static_cast<float>(x - fx), s = static_cast<float>(y - fy);
  const float t2 = t * t, t3 = t2 * t, ot = 1.0f - t;
  const float s2 = s * s, s3 = s2 * s, os = 1.0f - s;
  constexpr float sixth = 1.0f / 6.0f;
  const float wx[4] = {ot * ot * ot * sixth, (3.0f * t3 - 6.0f * t2 + 4.0f) * sixth,
                       (-3.0f * t3 + 3.0f * t2 + 3.0f * t + 1.0f) * sixth, t3 * sixth};
  const float wy[4] = {os * os * os * sixth, (3.0f * s3 - 6.0f * s2 + 4.0f) * sixth,
                       (-3.0f * s3 + 3.0f * s2 + 3.0f * s + 1.0f) * sixth, s3 * sixth};
  const int ix = fx - 1 + BsplineImage::pad();
  const int iy = fy - 1 + BsplineImage::pad();
  const auto step = coeff.step1();
  const float* row = coeff.ptr<float>(iy) + ix;
  float out = 0;
  for (int j = 0; j < 4; ++j, row += step) {
    out += wy[j] * (wx[0] * row[0] + wx[1] * row[1] + wx[2] * row[2] + wx[3] * row[3]);
  }
  return out;
}

// Per-thread scratch buffers, reused from facet to facet.
struct Scratch {
  std::vector<float> f, g, dxs, dys;
  std::vector<Vector6> sd;
  void resize(std::size_t n) {
    f.resize(n);
    g.resize(n);
    dxs.resize(n);
    dys.resize(n);
    sd.resize(n);
  }
};

}  // namespace

IcgnReference::IcgnReference(const BsplineImage& reference)
    : width(reference.width()), height(reference.height()) {
  reference.pixel_values_gradients(values, grad_x, grad_y);
}

IcgnRefiner::IcgnRefiner(const BsplineImage& reference, const BsplineImage& target,
                         const IcgnParams& params)
    : own_reference_(std::make_unique<const IcgnReference>(reference)),
      reference_(*own_reference_),
      target_(target),
      params_(params) {
  CV_Assert(reference.width() == target.width() && reference.height() == target.height());
}

IcgnRefiner::IcgnRefiner(const IcgnReference& reference, const BsplineImage& target,
                         const IcgnParams& params)
    : reference_(reference), target_(target), params_(params) {
  CV_Assert(reference.width == target.width() && reference.height == target.height());
}

IcgnResult IcgnRefiner::refine(int x0, int y0, int width, int height,
                               const std::array<double, 6>& initial) const {
  IcgnResult result;
  result.p = initial;
  const int n = width * height;
  const double cx = x0 + 0.5 * (width - 1), cy = y0 + 0.5 * (height - 1);

  // Reference facet: zero-mean values and steepest-descent images, once per facet.
  thread_local Scratch scratch;
  scratch.resize(static_cast<std::size_t>(n));
  auto& f = scratch.f;
  auto& g = scratch.g;
  auto& dxs = scratch.dxs;
  auto& dys = scratch.dys;
  auto& sd = scratch.sd;
  double f_mean = 0;
  for (int r = 0; r < height; ++r) {
    const float* v = reference_.values.ptr<float>(y0 + r) + x0;
    for (int c = 0; c < width; ++c)
      f_mean += v[c];
  }
  f_mean /= n;
  double f_norm_sq = 0;
  Matrix6 hessian = Matrix6::Zero();
  for (int r = 0, k = 0; r < height; ++r) {
    const float* v = reference_.values.ptr<float>(y0 + r) + x0;
    const float* gx = reference_.grad_x.ptr<float>(y0 + r) + x0;
    const float* gy = reference_.grad_y.ptr<float>(y0 + r) + x0;
    const double dy = y0 + r - cy;
    for (int c = 0; c < width; ++c, ++k) {
      const double dx = x0 + c - cx;
      dxs[k] = static_cast<float>(dx);
      dys[k] = static_cast<float>(dy);
      f[k] = static_cast<float>(v[c] - f_mean);
      f_norm_sq += static_cast<double>(f[k]) * f[k];
      sd[k] << gx[c], gx[c] * dx, gx[c] * dy, gy[c], gy[c] * dx, gy[c] * dy;
      hessian.noalias() += sd[k] * sd[k].transpose();
    }
  }
  const Eigen::LDLT<Matrix6> solver(hessian);
  const double f_norm = std::sqrt(f_norm_sq);
  if (solver.info() != Eigen::Success || !(f_norm > 0) || solver.vectorD().minCoeff() <= 0) {
    return result;
  }

  const cv::Mat& coeff = target_.coefficients();
  // Beyond the outer pixel centres the spline is only a mirror image of the inside, which
  // would bias the match: the final warp must keep the facet inside, to a tenth of a pixel
  // (several times the random error under noise, so that a border facet at rest is kept;
  // a sliver that thin adds no measurable bias). Iterates may reach half a pixel further.
  constexpr double final_tolerance = 0.1, iterate_tolerance = 0.5;
  const double min_xy = -iterate_tolerance, max_x = target_.width() - 1.0 + iterate_tolerance,
               max_y = target_.height() - 1.0 + iterate_tolerance;
  const double half_w = 0.5 * width, half_h = 0.5 * height;
  Eigen::Matrix3d warp = warp_matrix(result.p);
  for (int iter = 1; iter <= params_.max_iterations; ++iter) {
    const auto& p = result.p;
    const double a = 1.0 + p[1], b = p[2], e = p[4], d = 1.0 + p[5];
    const double tx = cx + p[0], ty = cy + p[3];
    // An affine warp takes the facet's extremes to its corners: checking those four keeps
    // every warped point inside.
    for (double dx : {x0 - cx, x0 + width - 1 - cx}) {
      for (double dy : {y0 - cy, y0 + height - 1 - cy}) {
        const double x = tx + a * dx + b * dy, y = ty + e * dx + d * dy;
        if (!(x >= min_xy && y >= min_xy && x <= max_x && y <= max_y)) {
          result.left_image = true;
          return result;
        }
      }
    }
    double g_sum = 0, g_sum_sq = 0;
    for (int k = 0; k < n; ++k) {
      const double x = tx + a * dxs[k] + b * dys[k];
      const double y = ty + e * dxs[k] + d * dys[k];
      const float value = spline_value(coeff, x, y);
      g[k] = value;
      g_sum += value;
      g_sum_sq += static_cast<double>(value) * value;
    }
    const double g_mean = g_sum / n;
    const double g_norm_sq = g_sum_sq - g_sum * g_mean;
    const double g_norm = std::sqrt(std::max(g_norm_sq, 0.0));
    if (!(g_norm > 0))
      return result;
    const double ratio = f_norm / g_norm;
    Vector6 gradient = Vector6::Zero();
    double znssd = 0;
    for (int k = 0; k < n; ++k) {
      const double residual = f[k] - ratio * (g[k] - g_mean);
      gradient += sd[k] * residual;
      znssd += residual * residual;
    }
    result.zncc = 1.0 - 0.5 * znssd / f_norm_sq;
    result.iterations = iter;
    const Vector6 dp = -solver.solve(gradient);
    std::array<double, 6> delta{};
    for (int i = 0; i < 6; ++i)
      delta[i] = dp(i);
    warp = warp * warp_matrix(delta).inverse();
    result.p = warp_parameters(warp);
    const double step = std::sqrt(dp(0) * dp(0) + dp(3) * dp(3) + std::pow(dp(1) * half_w, 2) +
                                  std::pow(dp(2) * half_h, 2) + std::pow(dp(4) * half_w, 2) +
                                  std::pow(dp(5) * half_h, 2));
    if (!std::isfinite(step))
      return result;
    if (step < params_.tolerance) {
      result.converged = true;
      break;
    }
  }
  // An affine warp takes the facet's extremes to the warped corners.
  const auto& p = result.p;
  for (double dx : {x0 - cx, x0 + width - 1 - cx}) {
    for (double dy : {y0 - cy, y0 + height - 1 - cy}) {
      const double x = cx + p[0] + (1.0 + p[1]) * dx + p[2] * dy;
      const double y = cy + p[3] + p[4] * dx + (1.0 + p[5]) * dy;
      if (x < -final_tolerance || y < -final_tolerance ||
          x > target_.width() - 1.0 + final_tolerance ||
          y > target_.height() - 1.0 + final_tolerance) {
        result.left_image = true;
        return result;
      }
    }
  }
  result.ok = true;
  return result;
}

}  // namespace grainflow::dic
