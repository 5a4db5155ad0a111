#include "grainflow/sph/drucker_prager.h"

#include <cmath>
#include <numbers>

namespace grainflow::sph {

namespace {

// α and k of the cone for a friction coefficient μ = tan φ and a cohesion c.
struct ConeSlope {
  double alpha, k;
};

ConeSlope cone_through(double mu, double cohesion, DruckerPragerCone cone) {
  if (cone == DruckerPragerCone::plane_strain) {
    const double root = std::sqrt(9.0 + 12.0 * mu * mu);
    return {mu / root, 3.0 * cohesion / root};
  }
  const double secant = std::sqrt(1.0 + mu * mu);
  const double sin_phi = mu / secant, cos_phi = 1.0 / secant;
  const double d = std::sqrt(3.0) *
                   (cone == DruckerPragerCone::triaxial_compression ? 3.0 - sin_phi : 3.0 + sin_phi);
  return {2.0 * sin_phi / d, 6.0 * cohesion * cos_phi / d};
}

}  // namespace

DruckerPragerCoefficients cone_coefficients(const DruckerPrager& dp) {
  const double deg = std::numbers::pi / 180.0;
  const ConeSlope phi = cone_through(std::tan(dp.friction_angle_deg * deg), dp.cohesion, dp.cone);
  const ConeSlope psi = cone_through(std::tan(dp.dilatancy_angle_deg * deg), 0.0, dp.cone);
  return {phi.alpha, psi.alpha, phi.k};
}

DruckerPragerCoefficients rate_coefficients(const DruckerPrager& dp,
                                            const DruckerPragerCoefficients& static_coefficients,
                                            const Deformation& d, const Stress& s) {
  const MuI& r = dp.mu_i;
  if (r.delta_mu <= 0.0)
    return static_coefficients;
  const double ev3 = d.volumetric() / 3.0;
  const double exx = d.dxx - ev3, eyy = d.dyy - ev3, ezz = d.dzz - ev3;
  const double rate =
      std::sqrt(2.0 * (exx * exx + eyy * eyy + ezz * ezz + 2.0 * d.dxy * d.dxy +
                       2.0 * (d.dxz * d.dxz + d.dyz * d.dyz)));
  const double p = -s.mean();
  double ratio = 1.0;  // I/(I₀ + I), the share of Δμ
  if (p > 0.0) {
    const double inertial = rate * r.grain_diameter / std::sqrt(p / r.grain_density);
    ratio = inertial / (r.i0 + inertial);
  }
  const double deg = std::numbers::pi / 180.0;
  const double mu = std::tan(dp.friction_angle_deg * deg) + r.delta_mu * ratio;
  const ConeSlope slope = cone_through(mu, dp.cohesion, dp.cone);
  return {slope.alpha, static_coefficients.alpha_psi, slope.k};
}

double yield_function(const DruckerPragerCoefficients& c, const Stress& s) {
  return c.alpha_phi * s.trace() + std::sqrt(s.j2()) - c.k_c;
}

ReturnMapResult return_map(const DruckerPragerCoefficients& c, const Elastic& e, Stress& s) {
  ReturnMapResult result;
  if (c.alpha_phi > 0.0) {
    const double i1 = s.trace();
    if (-c.alpha_phi * i1 + c.k_c < 0.0) {
      const double shift = (i1 - c.k_c / c.alpha_phi) / 3.0;
      s.xx -= shift;
      s.yy -= shift;
      s.zz -= shift;
      result.tension_cut = true;
    }
  }
  const double limit = std::max(0.0, -c.alpha_phi * s.trace() + c.k_c);
  const double sqrt_j2 = std::sqrt(s.j2());
  if (sqrt_j2 > limit) {
    const double r = limit / sqrt_j2;
    const double m = s.mean();
    s.xx = m + r * (s.xx - m);
    s.yy = m + r * (s.yy - m);
    s.zz = m + r * (s.zz - m);
    s.xy *= r;
    s.xz *= r;
    s.yz *= r;
    result.scaled = true;
    // Equivalent plastic strain √(2/3 εᵖ:εᵖ) of the removed deviator Δs = 2G εᵖ.
    result.plastic_strain = (1.0 - r) * sqrt_j2 / (std::sqrt(3.0) * e.shear_modulus);
  }
  return result;
}

double drucker_prager_update(const DruckerPragerCoefficients& c, const Elastic& e,
                             const Deformation& d, double dt, Stress& s) {
  Stress rate = jaumann_rotation(s, d) + elastic_rate(e, d);
  double plastic = 0.0;
  const double sqrt_j2 = std::sqrt(s.j2());
  const double scale = c.alpha_phi * std::abs(s.trace()) + sqrt_j2 + c.k_c;
  if (sqrt_j2 > 0.0 && yield_function(c, s) >= -1e-9 * scale) {
    const double m = s.mean();
    const double sdx = s.xx - m, sdy = s.yy - m, sdz = s.zz - m;
    const double s_dot_e = sdx * d.dxx + sdy * d.dyy + 2.0 * s.xy * d.dxy + sdz * d.dzz +
                           2.0 * (s.xz * d.dxz + s.yz * d.dyz);
    const double k = e.bulk_modulus, g = e.shear_modulus;
    const double lambda = (3.0 * c.alpha_phi * k * d.volumetric() + g / sqrt_j2 * s_dot_e) /
                          (9.0 * c.alpha_phi * c.alpha_psi * k + g);
    if (lambda > 0.0) {
      const double iso = 3.0 * c.alpha_psi * k, dev = g / sqrt_j2;
      rate.xx -= lambda * (iso + dev * sdx);
      rate.yy -= lambda * (iso + dev * sdy);
      rate.zz -= lambda * (iso + dev * sdz);
      rate.xy -= lambda * dev * s.xy;
      rate.xz -= lambda * dev * s.xz;
      rate.yz -= lambda * dev * s.yz;
      plastic += lambda * dt / std::sqrt(3.0);
    }
  }
  s = s + rate * dt;
  plastic += return_map(c, e, s).plastic_strain;
  return plastic;
}

}  // namespace grainflow::sph
