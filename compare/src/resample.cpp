#include "grainflow/compare/resample.h"

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <string>

#include "grainflow/common/error.h"
#include "grainflow/sph/cell_list.h"

namespace grainflow::compare {

PointSamples resample(const ParticleField& particles, const std::vector<double>& qx,
                      const std::vector<double>& qy, const ResampleParams& params) {
  if (!(params.smoothing_length > 0) || !std::isfinite(params.smoothing_length)) {
    throw ConfigError("resampling smoothing length must be positive, not " +
                      std::to_string(params.smoothing_length));
  }
  if (!(params.min_support > 0) || params.min_support > 1) {
    throw ConfigError("resampling min_support must be in (0, 1], not " +
                      std::to_string(params.min_support));
  }
  const sph::Kernel kernel = sph::make_kernel(params.kernel, 2, params.smoothing_length);
  const double support = kernel.support();
  sph::CellList cells;
  cells.build(particles.x.data(), particles.y.data(), particles.size(), support);

  const std::size_t n = qx.size();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const bool mls = params.method == ResampleMethod::mls;
  const double inv_h = 1.0 / params.smoothing_length;
  PointSamples out;
  out.vx.assign(n, nan);
  out.vy.assign(n, nan);
  out.support.assign(n, 0.0);
  out.covered.assign(n, 0);
  const long count = static_cast<long>(n);
#pragma omp parallel for schedule(dynamic, 256)
  for (long q = 0; q < count; ++q) {
    const auto i = static_cast<std::size_t>(q);
    // The weighted moments of the basis (1, ξ, η), ξ, η the offsets over h, and of the
    // two fields against it.
    Eigen::Matrix3d moments = Eigen::Matrix3d::Zero();
    Eigen::Vector3d fx = Eigen::Vector3d::Zero(), fy = Eigen::Vector3d::Zero();
    cells.for_each_candidate(qx[i], qy[i], [&](std::uint32_t j) {
      const double dx = particles.x[j] - qx[i], dy = particles.y[j] - qy[i];
      const double r = std::sqrt(dx * dx + dy * dy);
      if (r >= support)
        return;
      const double w = particles.volume[j] * sph::kernel_value(kernel, r);
      const Eigen::Vector3d basis(1.0, dx * inv_h, dy * inv_h);
      if (mls)
        moments.noalias() += w * basis * basis.transpose();
      else
        moments(0, 0) += w;
      fx += (w * particles.vx[j]) * basis;
      fy += (w * particles.vy[j]) * basis;
    });
    const double s = moments(0, 0);
    out.support[i] = s;
    if (s < params.min_support)
      continue;
    out.covered[i] = 1;
    out.vx[i] = fx(0) / s;
    out.vy[i] = fy(0) / s;
    if (mls) {
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(moments, Eigen::EigenvaluesOnly);
      const Eigen::Vector3d lambda = eig.eigenvalues();  // ascending
      if (lambda(0) > 1e-6 * lambda(2)) {
        const Eigen::LDLT<Eigen::Matrix3d> fit(moments);
        out.vx[i] = fit.solve(fx)(0);
        out.vy[i] = fit.solve(fy)(0);
      }
    }
  }
  return out;
}

}  // namespace grainflow::compare
