#pragma once
// Particle fields onto points, by one of two estimates with the weights w_j = V_j W(x - x_j, h),
// V_j = m_j / rho_j:
// - the Shepard-normalised SPH sum (Shepard 1968; as used for SPH post-processing by e.g.
//   Bui et al. 2008), f(x) = sum_j w_j f_j / sum_j w_j. It reproduces a constant field
//   only: where the neighbours lie on one side (a free surface) a linear field comes out
//   as its value at their weighted centroid, up to about h/2 inside the material;
// - moving least squares with a linear basis (Lancaster & Salkauskas 1981; in SPH the
//   corrected interpolation of Belytschko et al. 1998, Comput. Methods Appl. Mech. Eng.
//   139:3), f(x) = a, where a + b·(x_j − x) fits the f_j with the weights w_j. It
//   reproduces every linear field exactly, at a free surface too; where the neighbours
//   do not span the plane (fewer than three, or all on one line: the 3 × 3 moment matrix
//   has a reciprocal condition number below 1e-6) it falls back to the Shepard sum.
// The Shepard denominator S(x) = sum_j w_j is the kernel sum: about 1 inside the material,
// 1/2 on a flat free surface and 0 outside, so a point with S below `min_support` has
// too little material around it and is masked (NaN) rather than extrapolated.
//
// Threading: resample() parallelises over the query points with OpenMP; the result does
// not depend on the thread count.

#include <cstdint>
#include <vector>

#include "grainflow/sph/kernel.h"

namespace grainflow::compare {

// Particles of one instant, in simulation coordinates.
struct ParticleField {
  std::vector<double> x, y;    // [m]
  std::vector<double> vx, vy;  // [m/s]
  std::vector<double> volume;  // m/rho [m^2 per metre of depth]
  std::size_t size() const { return x.size(); }
};

enum class ResampleMethod { shepard, mls };

struct ResampleParams {
  double smoothing_length = 1e-3;  // h [m]; the support is 2h
  sph::KernelType kernel = sph::KernelType::cubic_spline;
  double min_support = 0.5;  // kernel sum below which a point is masked [-]
  ResampleMethod method = ResampleMethod::mls;
};

struct PointSamples {
  std::vector<double> vx, vy;         // velocity [m/s]; NaN where masked
  std::vector<double> support;        // kernel sum S [-]
  std::vector<std::uint8_t> covered;  // 1 where S >= min_support
};

// Throws ConfigError for h <= 0 or min_support outside (0, 1].
PointSamples resample(const ParticleField& particles, const std::vector<double>& qx,
                      const std::vector<double>& qy, const ResampleParams& params);

}  // namespace grainflow::compare
