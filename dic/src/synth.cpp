#include "grainflow/dic/synth.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

namespace grainflow::dic {
namespace {

// SplitMix64 (Steele, Lea & Flood 2014): decorrelates the per-row seeds.
std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

cv::Mat render_region(const SpecklePattern& pattern, const Motion& motion, double frame, int x0,
                      int y0, int width, int height) {
  cv::Mat image(height, width, CV_64F);
#pragma omp parallel for schedule(static)
  for (int row = 0; row < height; ++row) {
    auto* out = image.ptr<double>(row);
    for (int col = 0; col < width; ++col) {
      const auto X = motion.inverse(x0 + col, y0 + row, frame);
      out[col] = pattern.intensity(X[0], X[1]);
    }
  }
  return image;
}

}  // namespace

cv::Mat render_ideal(const SpecklePattern& pattern, const Motion& motion, double frame, int width,
                     int height) {
  return render_region(pattern, motion, frame, 0, 0, width, height);
}

DeformedSpot deform_spot(double x, double y, double radius, double amplitude,
                         const std::array<double, 4>& F) {
  // B = F F^T, M = B^-1 / r^2. The extent uses the largest semi-axis r sqrt(lambda_max(B)).
  const double bxx = F[0] * F[0] + F[1] * F[1];
  const double bxy = F[0] * F[2] + F[1] * F[3];
  const double byy = F[2] * F[2] + F[3] * F[3];
  const double det = bxx * byy - bxy * bxy;
  DeformedSpot s;
  s.x = x;
  s.y = y;
  s.amplitude = amplitude;
  const double r2 = radius * radius;
  s.m_xx = byy / (det * r2);
  s.m_xy = -bxy / (det * r2);
  s.m_yy = bxx / (det * r2);
  const double mean = 0.5 * (bxx + byy);
  const double lambda_max = mean + std::sqrt(std::max(0.0, mean * mean - det));
  s.extent = std::sqrt(std::log(1e12)) * radius * std::sqrt(lambda_max);
  return s;
}

cv::Mat render_spots(const std::vector<DeformedSpot>& spots, double background, int width,
                     int height) {
  // Product of (1 - a g) per pixel, as SpecklePattern::intensity blends its spots.
  cv::Mat clear(height, width, CV_64F, cv::Scalar(1.0));
  for (const DeformedSpot& s : spots) {
    const int c0 = std::max(0, static_cast<int>(std::floor(s.x - s.extent)));
    const int c1 = std::min(width - 1, static_cast<int>(std::ceil(s.x + s.extent)));
    const int r0 = std::max(0, static_cast<int>(std::floor(s.y - s.extent)));
    const int r1 = std::min(height - 1, static_cast<int>(std::ceil(s.y + s.extent)));
    for (int row = r0; row <= r1; ++row) {
      auto* out = clear.ptr<double>(row);
      const double dy = row - s.y;
      for (int col = c0; col <= c1; ++col) {
        const double dx = col - s.x;
        const double q = s.m_xx * dx * dx + 2 * s.m_xy * dx * dy + s.m_yy * dy * dy;
        if (q < 27.7)
          out[col] *= 1.0 - s.amplitude * std::exp(-q);  // e^-27.7 ~ 1e-12
      }
    }
  }
  cv::Mat image;
  clear.convertTo(image, CV_64F, -(1.0 - background), 1.0);  // 1 - clear, scaled
  return image;
}

cv::Mat apply_camera(const cv::Mat& ideal, int frame, const CameraParams& camera) {
  const double full_scale = camera.bit_depth == 16 ? 65535.0 : 255.0;
  cv::Mat out(ideal.rows, ideal.cols, camera.bit_depth == 16 ? CV_16U : CV_8U);
  const std::uint64_t frame_seed = mix(camera.noise_seed ^ mix(static_cast<std::uint64_t>(frame)));
  auto draw_row = [&](int row) {
    // One generator per row, seeded from (seed, frame, row): the same noise for any
    // number of threads and in any order of rows.
    std::mt19937_64 rng(mix(frame_seed + static_cast<std::uint64_t>(row)));
    std::normal_distribution<double> read_noise(0.0, 1.0);
    const auto* in = ideal.ptr<double>(row);
    for (int col = 0; col < ideal.cols; ++col) {
      double v = camera.offset + camera.contrast * in[col];
      if (camera.full_well > 0) {
        const double electrons = std::max(0.0, v) * camera.full_well;
        std::poisson_distribution<long long> shot(electrons);
        v = electrons > 0 ? static_cast<double>(shot(rng)) / camera.full_well : 0.0;
      }
      if (camera.noise_sigma > 0)
        v += camera.noise_sigma * read_noise(rng);
      const double level = std::clamp(std::round(v * full_scale), 0.0, full_scale);
      if (camera.bit_depth == 16) {
        out.at<std::uint16_t>(row, col) = static_cast<std::uint16_t>(level);
      } else {
        out.at<std::uint8_t>(row, col) = static_cast<std::uint8_t>(level);
      }
    }
  };
  // std::poisson_distribution calls lgamma, which stores the sign of the result in the
  // global signgam (glibc: "MT-Unsafe race:signgam"), a data race when two threads draw
  // shot noise at once. Rows with shot noise are therefore drawn one at a time; without
  // it, in parallel.
  if (camera.full_well > 0) {
    for (int row = 0; row < ideal.rows; ++row)
      draw_row(row);
  } else {
#pragma omp parallel for schedule(static)
    for (int row = 0; row < ideal.rows; ++row)
      draw_row(row);
  }
  return out;
}

cv::Mat render_frame(const SpecklePattern& pattern, const Motion& motion, int frame,
                     const CameraParams& camera) {
  cv::Mat ideal;
  if (camera.blur_sigma > 0) {
    // Render a border wide enough for the blur kernel, so the crop has no edge effect.
    const int border = static_cast<int>(std::ceil(4 * camera.blur_sigma));
    cv::Mat wide = render_region(pattern, motion, frame, -border, -border,
                                 camera.width + 2 * border, camera.height + 2 * border);
    cv::Mat blurred;
    cv::GaussianBlur(wide, blurred, cv::Size(2 * border + 1, 2 * border + 1), camera.blur_sigma,
                     camera.blur_sigma, cv::BORDER_REFLECT);
    ideal = blurred(cv::Rect(border, border, camera.width, camera.height)).clone();
  } else {
    ideal = render_ideal(pattern, motion, frame, camera.width, camera.height);
  }
  return apply_camera(ideal, frame, camera);
}

}  // namespace grainflow::dic
