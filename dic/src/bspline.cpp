#include "grainflow/dic/bspline.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace grainflow::dic {

namespace {

constexpr double kPole = -0.26794919243112270;  // sqrt(3) - 2, the cubic B-spline pole

// Mirror-symmetric index into [0, n) (whole-sample symmetry, as the prefilter assumes).
int mirror(int i, int n) {
  if (n == 1)
    return 0;
  const int period = 2 * (n - 1);
  i = std::abs(i) % period;
  return i < n ? i : period - i;
}

// Cubic B-spline weights for the samples at floor(x) - 1 ... floor(x) + 2 and t = x - floor.
inline void weights(double t, double w[4]) {
  const double t2 = t * t, t3 = t2 * t, s = 1.0 - t;
  w[0] = s * s * s / 6.0;
  w[1] = (3.0 * t3 - 6.0 * t2 + 4.0) / 6.0;
  w[2] = (-3.0 * t3 + 3.0 * t2 + 3.0 * t + 1.0) / 6.0;
  w[3] = t3 / 6.0;
}

inline void derivative_weights(double t, double d[4]) {
  const double t2 = t * t, s = 1.0 - t;
  d[0] = -0.5 * s * s;
  d[1] = 0.5 * (3.0 * t2 - 4.0 * t);
  d[2] = 0.5 * (-3.0 * t2 + 2.0 * t + 1.0);
  d[3] = 0.5 * t2;
}

// The column pass of bspline_prefilter() run on whole rows at once, so that the memory is
// walked row by row (and vectorised) instead of one strided column at a time.
void prefilter_columns(cv::Mat& work) {
  const int n = work.rows, w = work.cols;
  if (n < 2)
    return;
  const double z = kPole;
  const double gain = (1.0 - z) * (1.0 - 1.0 / z);
  auto row = [&](int r) { return work.ptr<double>(r); };
  for (int r = 0; r < n; ++r) {
    double* p = row(r);
    for (int c = 0; c < w; ++c)
      p[c] *= gain;
  }
  const int horizon = static_cast<int>(std::ceil(std::log(1e-12) / std::log(std::abs(z))));
  std::vector<double> sum(row(0), row(0) + w);
  if (horizon < n) {
    double zn = z;
    for (int k = 1; k < horizon; ++k) {
      const double* p = row(k);
      for (int c = 0; c < w; ++c)
        sum[c] += zn * p[c];
      zn *= z;
    }
  } else {
    double zn = z;
    const double iz = 1.0 / z;
    double z2n = std::pow(z, n - 1);
    const double* last = row(n - 1);
    for (int c = 0; c < w; ++c)
      sum[c] += z2n * last[c];
    z2n *= z2n * iz;
    for (int k = 1; k <= n - 2; ++k) {
      const double* p = row(k);
      for (int c = 0; c < w; ++c)
        sum[c] += (zn + z2n) * p[c];
      zn *= z;
      z2n *= iz;
    }
    for (int c = 0; c < w; ++c)
      sum[c] /= (1.0 - zn * zn);
  }
  std::copy(sum.begin(), sum.end(), row(0));
  for (int k = 1; k < n; ++k) {
    double* p = row(k);
    const double* q = row(k - 1);
    for (int c = 0; c < w; ++c)
      p[c] += z * q[c];
  }
  {
    double* p = row(n - 1);
    const double* q = row(n - 2);
    for (int c = 0; c < w; ++c)
      p[c] = (z / (z * z - 1.0)) * (z * q[c] + p[c]);
  }
  for (int k = n - 2; k >= 0; --k) {
    double* p = row(k);
    const double* q = row(k + 1);
    for (int c = 0; c < w; ++c)
      p[c] = z * (q[c] - p[c]);
  }
}

}  // namespace

// Thevenaz, Blu & Unser 2000 ("Interpolation revisited", IEEE TMI 19:739,
// doi 10.1109/42.875199) give this form of Unser's recursive filter with exact mirror
// initialisation.
void bspline_prefilter(double* data, int n, int stride) {
  if (n < 2)
    return;
  const double z = kPole;
  const double gain = (1.0 - z) * (1.0 - 1.0 / z);
  auto at = [&](int i) -> double& { return data[static_cast<std::ptrdiff_t>(i) * stride]; };
  for (int i = 0; i < n; ++i)
    at(i) *= gain;

  // Causal initialisation: sum of z^k c[k] over the mirrored signal, truncated where
  // |z|^k < 1e-12 (about 21 terms) or exact for short signals.
  const int horizon = static_cast<int>(std::ceil(std::log(1e-12) / std::log(std::abs(z))));
  double sum;
  if (horizon < n) {
    double zn = z;
    sum = at(0);
    for (int k = 1; k < horizon; ++k) {
      sum += zn * at(k);
      zn *= z;
    }
  } else {
    double zn = z;
    const double iz = 1.0 / z;
    double z2n = std::pow(z, n - 1);
    sum = at(0) + z2n * at(n - 1);
    z2n *= z2n * iz;
    for (int k = 1; k <= n - 2; ++k) {
      sum += (zn + z2n) * at(k);
      zn *= z;
      z2n *= iz;
    }
    sum /= (1.0 - zn * zn);
  }
  at(0) = sum;
  for (int k = 1; k < n; ++k)
    at(k) += z * at(k - 1);
  at(n - 1) = (z / (z * z - 1.0)) * (z * at(n - 2) + at(n - 1));
  for (int k = n - 2; k >= 0; --k)
    at(k) = z * (at(k + 1) - at(k));
}

BsplineImage::BsplineImage(const cv::Mat& image) : width_(image.cols), height_(image.rows) {
  CV_Assert(image.channels() == 1 && !image.empty());
  // The double-precision work image is kept per thread (see fft_correlator.cpp: fresh
  // megabytes per frame cost a page fault per page).
  thread_local cv::Mat work;
  image.convertTo(work, CV_64F);
  for (int r = 0; r < height_; ++r)
    bspline_prefilter(work.ptr<double>(r), width_, 1);
  prefilter_columns(work);
  const int p = pad();
  coeff_.create(height_ + 2 * p, width_ + 2 * p, CV_32F);
  for (int r = 0; r < coeff_.rows; ++r) {
    const double* src = work.ptr<double>(mirror(r - p, height_));
    float* dst = coeff_.ptr<float>(r);
    for (int c = 0; c < coeff_.cols; ++c)
      dst[c] = static_cast<float>(src[mirror(c - p, width_)]);
  }
}

double BsplineImage::value(double x, double y) const {
  const double fx = std::floor(x), fy = std::floor(y);
  double wx[4], wy[4];
  weights(x - fx, wx);
  weights(y - fy, wy);
  const int ix = static_cast<int>(fx) - 1 + pad(), iy = static_cast<int>(fy) - 1 + pad();
  double out = 0;
  for (int j = 0; j < 4; ++j) {
    const float* row = coeff_.ptr<float>(iy + j) + ix;
    out += wy[j] * (wx[0] * row[0] + wx[1] * row[1] + wx[2] * row[2] + wx[3] * row[3]);
  }
  return out;
}

void BsplineImage::value_gradient(double x, double y, double& value, double& gx, double& gy) const {
  const double fx = std::floor(x), fy = std::floor(y);
  double wx[4], wy[4], dx[4], dy[4];
  weights(x - fx, wx);
  weights(y - fy, wy);
  derivative_weights(x - fx, dx);
  derivative_weights(y - fy, dy);
  const int ix = static_cast<int>(fx) - 1 + pad(), iy = static_cast<int>(fy) - 1 + pad();
  value = gx = gy = 0;
  for (int j = 0; j < 4; ++j) {
    const float* row = coeff_.ptr<float>(iy + j) + ix;
    const double sv = wx[0] * row[0] + wx[1] * row[1] + wx[2] * row[2] + wx[3] * row[3];
    const double sd = dx[0] * row[0] + dx[1] * row[1] + dx[2] * row[2] + dx[3] * row[3];
    value += wy[j] * sv;
    gx += wy[j] * sd;
    gy += dy[j] * sv;
  }
}

void BsplineImage::pixel_values_gradients(cv::Mat& value, cv::Mat& gx, cv::Mat& gy) const {
  // At a pixel centre t = 0: weights (1/6, 4/6, 1/6) and derivative weights (-1/2, 0, 1/2)
  // on the samples at -1, 0, +1. Single precision, the precision of the results, in a
  // loop the compiler vectorises.
  value.create(height_, width_, CV_32F);
  gx.create(height_, width_, CV_32F);
  gy.create(height_, width_, CV_32F);
  const int p = pad();
  constexpr float sixth_sq = 1.0f / 36.0f, twelfth = 1.0f / 12.0f;
  for (int r = 0; r < height_; ++r) {
    const float* __restrict up = coeff_.ptr<float>(r + p - 1) + p;
    const float* __restrict mid = coeff_.ptr<float>(r + p) + p;
    const float* __restrict down = coeff_.ptr<float>(r + p + 1) + p;
    float* __restrict v = value.ptr<float>(r);
    float* __restrict ox = gx.ptr<float>(r);
    float* __restrict oy = gy.ptr<float>(r);
    for (int c = 0; c < width_; ++c) {
      const float col_up = up[c - 1] + 4.0f * up[c] + up[c + 1];
      const float col_mid = mid[c - 1] + 4.0f * mid[c] + mid[c + 1];
      const float col_down = down[c - 1] + 4.0f * down[c] + down[c + 1];
      v[c] = (col_up + 4.0f * col_mid + col_down) * sixth_sq;
      oy[c] = (col_down - col_up) * twelfth;
      ox[c] = ((up[c + 1] - up[c - 1]) + 4.0f * (mid[c + 1] - mid[c - 1]) +
               (down[c + 1] - down[c - 1])) *
              twelfth;
    }
  }
}

}  // namespace grainflow::dic
