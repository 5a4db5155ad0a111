#pragma once
// Terms of the momentum pair sum that the 2-D and the 3-D solver share (private to
// sph/src), for one pair (double) or for four in lanes (lanes::Double4, pair_lanes.h):
// Monaghan's artificial viscosity Πᵢⱼ and the factor fᵢⱼ⁴ of Gray, Monaghan & Swift's
// artificial stress (solver.h). Each is written in the order of operations both solvers
// used before they shared it, so every solver gives the bits it gave then.
#include <algorithm>

#include "pair_lanes.h"

namespace grainflow::sph::pair_terms {

// The constants of Πᵢⱼ: h, η² = 0.01 h², α, β.
struct Viscosity {
  double h, eta2, alpha, beta;
};

// fᵢⱼ⁴ = (W(rᵢⱼ)/W(Δx))⁴, from W and 1/W(Δx).
template <class T>
[[gnu::always_inline]] inline T tensile_factor(const T& w, double inv_wdx) {
  const T fw = w * inv_wdx;
  return (fw * fw) * (fw * fw);
}

// h min(vᵢⱼ·xᵢⱼ, 0): non-zero for approaching pairs only; in lanes without a branch (the
// sign of vᵢⱼ·xᵢⱼ is random across the neighbours).
[[gnu::always_inline]] inline double approach_rate(double approach, double h) {
  return h * std::min(approach, 0.0);
}
[[gnu::always_inline]] inline lanes::Double4 approach_rate(const lanes::Double4& approach,
                                                           double h) {
  const lanes::Double4 zero = {};
  return h * (approach < zero ? approach : zero);
}

// Πᵢⱼ = μ (−α c̄ (r² + η²) + β μ) / ((r² + η²)² ρ̄) with μ = approach_rate(vᵢⱼ·xᵢⱼ),
// from vᵢⱼ·xᵢⱼ, r² = |xᵢⱼ|², minus_alpha_c = −α c̄ and rho_sum = ρᵢ + ρⱼ = 2 ρ̄ (one
// division; r² + η² > 0 keeps a pair at r = 0, the lanes' null entries, finite).
template <class T>
[[gnu::always_inline]] inline T artificial_viscosity(const Viscosity& k, const T& approach,
                                                     const T& r2, const T& minus_alpha_c,
                                                     const T& rho_sum) {
  const T hv = approach_rate(approach, k.h);
  const T d = r2 + k.eta2;
  return hv * (minus_alpha_c * d + k.beta * hv) / (0.5 * d * d * rho_sum);
}

}  // namespace grainflow::sph::pair_terms
