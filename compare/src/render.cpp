#include "grainflow/compare/render.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <string>
#include <unordered_map>

#include "grainflow/common/error.h"
#include "grainflow/compare/resample.h"
#include "grainflow/sph/cell_list.h"
#include "grainflow/sph/kernel.h"

namespace grainflow::compare {
namespace {

std::unordered_map<std::int64_t, std::size_t> index_by_id(const ParticleSnapshot& s) {
  std::unordered_map<std::int64_t, std::size_t> map;
  map.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i)
    map.emplace(s.id[i], i);
  return map;
}

}  // namespace

ParticleSnapshot interpolate_snapshots(const std::vector<ParticleSnapshot>& snapshots, double t) {
  if (snapshots.empty())
    throw InputError("no simulation snapshots to interpolate");
  const double first = snapshots.front().time, last = snapshots.back().time;
  if (t < first - 1e-12 || t > last + 1e-12) {
    throw InputError("time " + std::to_string(t) + " s is outside the simulated span [" +
                     std::to_string(first) + ", " + std::to_string(last) + "] s");
  }
  std::size_t k = 0;
  while (k + 2 < snapshots.size() && snapshots[k + 1].time < t)
    ++k;
  const ParticleSnapshot& a = snapshots[k];
  if (snapshots.size() == 1 || std::abs(t - a.time) < 1e-15) {
    ParticleSnapshot out = a;
    out.time = t;
    return out;
  }
  const ParticleSnapshot& b = snapshots[k + 1];
  const double s = std::clamp((t - a.time) / (b.time - a.time), 0.0, 1.0);
  const auto in_b = index_by_id(b);
  const bool velocities = a.vx.size() == a.size() && b.vx.size() == b.size();
  ParticleSnapshot out;
  out.time = t;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto found = in_b.find(a.id[i]);
    if (found == in_b.end())
      continue;  // left through an outlet before b
    const std::size_t j = found->second;
    out.id.push_back(a.id[i]);
    out.x.push_back(a.x[i] + s * (b.x[j] - a.x[i]));
    out.y.push_back(a.y[i] + s * (b.y[j] - a.y[i]));
    out.volume.push_back(a.volume[i] + s * (b.volume[j] - a.volume[i]));
    if (velocities) {
      out.vx.push_back(a.vx[i] + s * (b.vx[j] - a.vx[i]));
      out.vy.push_back(a.vy[i] + s * (b.vy[j] - a.vy[i]));
    }
  }
  return out;
}

MaterialSpeckles::MaterialSpeckles(const ParticleSnapshot& reference,
                                   const dic::SpeckleParams& speckle, const Alignment& alignment,
                                   double smoothing_length)
    : alignment_(alignment), background_(speckle.background) {
  validate(alignment);
  if (reference.size() == 0)
    throw InputError("the reference snapshot holds no particles");
  // Seed spots over the material's bounding box as seen in the image.
  double px0 = 1e300, py0 = 1e300, px1 = -1e300, py1 = -1e300;
  for (std::size_t i = 0; i < reference.size(); ++i) {
    const auto p = sim_to_pixel(alignment, reference.x[i], reference.y[i]);
    px0 = std::min(px0, p[0]);
    py0 = std::min(py0, p[1]);
    px1 = std::max(px1, p[0]);
    py1 = std::max(py1, p[1]);
  }
  dic::SpeckleParams seeded = speckle;
  seeded.width = px1 - px0;
  seeded.height = py1 - py0;
  seeded.margin = 0;
  const dic::SpecklePattern pattern(seeded);

  const sph::Kernel kernel = sph::make_kernel(sph::KernelType::cubic_spline, 2, smoothing_length);
  sph::CellList cells;
  cells.build(reference.x.data(), reference.y.data(), reference.size(), kernel.support());
  first_.push_back(0);
  for (const dic::Spot& spot : pattern.spots()) {
    const auto P = pixel_to_sim(alignment, spot.x + px0, spot.y + py0);
    double sum = 0;
    const std::size_t start = carrier_id_.size();
    cells.for_each_candidate(P[0], P[1], [&](std::uint32_t j) {
      const double dx = reference.x[j] - P[0], dy = reference.y[j] - P[1];
      const double r = std::sqrt(dx * dx + dy * dy);
      if (r >= kernel.support())
        return;
      const double w = reference.volume[j] * sph::kernel_value(kernel, r);
      sum += w;
      carrier_id_.push_back(reference.id[j]);
      carrier_weight_.push_back(w);
      carrier_dx_.push_back(dx);
      carrier_dy_.push_back(dy);
    });
    // Only spots inside the material (a kernel sum near 1, at least 1/2 at a free surface)
    // and carried by enough particles for a deformation fit are kept.
    if (sum < 0.5 || carrier_id_.size() - start < 4) {
      carrier_id_.resize(start);
      carrier_weight_.resize(start);
      carrier_dx_.resize(start);
      carrier_dy_.resize(start);
      continue;
    }
    for (std::size_t k = start; k < carrier_weight_.size(); ++k)
      carrier_weight_[k] /= sum;
    centre_x_.push_back(P[0]);
    centre_y_.push_back(P[1]);
    radius_.push_back(spot.radius);
    amplitude_.push_back(spot.amplitude);
    first_.push_back(static_cast<std::uint32_t>(carrier_id_.size()));
  }
}

std::vector<dic::DeformedSpot> MaterialSpeckles::spots_at(const ParticleSnapshot& current) const {
  const auto where = index_by_id(current);
  const std::size_t n = size();
  std::vector<dic::DeformedSpot> spots(n);
  std::vector<std::uint8_t> kept(n, 0);
  // The image axes are the simulation axes flipped and rotated: F_image = A F A^-1.
  const auto ex = sim_vector_to_image(alignment_, 1, 0), ey = sim_vector_to_image(alignment_, 0, 1);
  Eigen::Matrix2d A;
  A << ex[0], ey[0], ex[1], ey[1];
  const Eigen::Matrix2d A_inv = A.inverse();
  const long count = static_cast<long>(n);
#pragma omp parallel for schedule(dynamic, 64)
  for (long s = 0; s < count; ++s) {
    const auto i = static_cast<std::size_t>(s);
    // Weighted means of the carriers' reference offsets D_j = X_j - P and current
    // positions x_j, then the affine fit x_j = c + F D_j: exact for any homogeneous
    // deformation, also where the carriers sit on one side (a free surface).
    double w_sum = 0;
    Eigen::Vector2d D_mean = Eigen::Vector2d::Zero(), x_mean = Eigen::Vector2d::Zero();
    for (std::uint32_t k = first_[i]; k < first_[i + 1]; ++k) {
      const auto found = where.find(carrier_id_[k]);
      if (found == where.end())
        continue;
      const std::size_t j = found->second;
      const double w = carrier_weight_[k];
      w_sum += w;
      D_mean += w * Eigen::Vector2d(carrier_dx_[k], carrier_dy_[k]);
      x_mean += w * Eigen::Vector2d(current.x[j], current.y[j]);
    }
    if (w_sum < 0.5)
      continue;  // most carriers are gone: the material left the view
    D_mean /= w_sum;
    x_mean /= w_sum;
    Eigen::Matrix2d DD = Eigen::Matrix2d::Zero(), dD = Eigen::Matrix2d::Zero();
    for (std::uint32_t k = first_[i]; k < first_[i + 1]; ++k) {
      const auto found = where.find(carrier_id_[k]);
      if (found == where.end())
        continue;
      const std::size_t j = found->second;
      const Eigen::Vector2d D = Eigen::Vector2d(carrier_dx_[k], carrier_dy_[k]) - D_mean;
      const Eigen::Vector2d d = Eigen::Vector2d(current.x[j], current.y[j]) - x_mean;
      DD += carrier_weight_[k] * D * D.transpose();
      dD += carrier_weight_[k] * d * D.transpose();
    }
    Eigen::Matrix2d F = Eigen::Matrix2d::Identity();
    if (std::abs(DD.determinant()) > 1e-30)
      F = dD * DD.inverse();
    if (!(F.determinant() > 0.05))
      F = Eigen::Matrix2d::Identity();  // a degenerate fit
    const Eigen::Matrix2d Fi = A * F * A_inv;
    const Eigen::Vector2d c = x_mean - F * D_mean;  // where the fit puts P
    const auto p = sim_to_pixel(alignment_, c.x(), c.y());
    spots[i] = dic::deform_spot(p[0], p[1], radius_[i], amplitude_[i],
                                {Fi(0, 0), Fi(0, 1), Fi(1, 0), Fi(1, 1)});
    kept[i] = 1;
  }
  std::vector<dic::DeformedSpot> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (kept[i])
      out.push_back(spots[i]);
  }
  return out;
}

void draw_walls(cv::Mat& ideal, const WallLines& walls, const Alignment& alignment,
                double thickness_px, double level) {
  // Sub-pixel line positions through OpenCV's fixed-point coordinates (4 fractional bits).
  constexpr int shift = 4;
  for (const auto& line : walls) {
    std::vector<cv::Point> points;
    for (const auto& vertex : line) {
      const auto p = sim_to_pixel(alignment, vertex[0], vertex[1]);
      points.emplace_back(static_cast<int>(std::lround(p[0] * (1 << shift))),
                          static_cast<int>(std::lround(p[1] * (1 << shift))));
    }
    if (points.size() < 2)
      continue;
    cv::polylines(ideal, points, false, cv::Scalar(level),
                  std::max(1, static_cast<int>(std::lround(thickness_px))), cv::LINE_AA, shift);
  }
}

PixelDisplacement true_displacement(const ParticleSnapshot& from, const ParticleSnapshot& to,
                                    const Alignment& alignment, double smoothing_length, int width,
                                    int height, double min_support) {
  const auto in_to = index_by_id(to);
  ParticleField moving;
  for (std::size_t i = 0; i < from.size(); ++i) {
    const auto found = in_to.find(from.id[i]);
    if (found == in_to.end())
      continue;
    const std::size_t j = found->second;
    moving.x.push_back(from.x[i]);
    moving.y.push_back(from.y[i]);
    // The displacement is carried as a "velocity" through the same Shepard sum.
    moving.vx.push_back(to.x[j] - from.x[i]);
    moving.vy.push_back(to.y[j] - from.y[i]);
    moving.volume.push_back(from.volume[i]);
  }
  std::vector<double> qx, qy;
  qx.reserve(static_cast<std::size_t>(width) * height);
  qy.reserve(qx.capacity());
  for (int row = 0; row < height; ++row) {
    for (int col = 0; col < width; ++col) {
      const auto p = pixel_to_sim(alignment, col, row);
      qx.push_back(p[0]);
      qy.push_back(p[1]);
    }
  }
  ResampleParams params;
  params.smoothing_length = smoothing_length;
  params.min_support = min_support;
  // The Shepard sum: the rendered series and their truth stay what they were (the pixels
  // at the material's edge move with the centroid of the particles around them).
  params.method = ResampleMethod::shepard;
  const PointSamples s = resample(moving, qx, qy, params);
  PixelDisplacement out;
  out.u.create(height, width, CV_32F);
  out.v.create(height, width, CV_32F);
  out.covered.create(height, width, CV_8U);
  for (int row = 0; row < height; ++row) {
    for (int col = 0; col < width; ++col) {
      const std::size_t k = static_cast<std::size_t>(row) * width + col;
      const auto d = sim_vector_to_pixels(alignment, s.vx[k], s.vy[k]);
      out.u.at<float>(row, col) = s.covered[k] ? static_cast<float>(d[0]) : 0.f;
      out.v.at<float>(row, col) = s.covered[k] ? static_cast<float>(d[1]) : 0.f;
      out.covered.at<std::uint8_t>(row, col) = s.covered[k];
    }
  }
  return out;
}

}  // namespace grainflow::compare
