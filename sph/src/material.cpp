#include "grainflow/sph/material.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace grainflow::sph {

Material scaled_material(const Material& m, double scale) {
  Material out = m;
  out.elastic.bulk_modulus *= scale;
  out.elastic.shear_modulus *= scale;
  if (auto* krieg = std::get_if<Krieg>(&out.model))
    for (double& p : krieg->curve_pressure)
      p *= scale;
  return out;
}

double sound_speed(const Material& m) {
  return std::sqrt(m.elastic.p_wave_modulus() / m.density);
}

namespace {

// b of the cone q ≤ 3b p without cohesion (material.h), 0 where there is none.
double cone_slope(const Material& m) {
  if (const auto* dp = std::get_if<DruckerPrager>(&m.model))
    return std::sqrt(3.0) * plane_strain_coefficients(*dp).alpha_phi;
  return std::sqrt(std::max(std::get<Krieg>(m.model).a2, 0.0) / 3.0);
}

K0Range k0_range(double b) {
  const double inf = std::numeric_limits<double>::infinity();
  return {(1.0 - b) / (1.0 + 2.0 * b), 2.0 * b < 1.0 ? (1.0 + b) / (1.0 - 2.0 * b) : inf};
}

}  // namespace

bool admits(const Material& m, const Stress& s) {
  if (const auto* dp = std::get_if<DruckerPrager>(&m.model)) {
    const DruckerPragerCoefficients c = plane_strain_coefficients(*dp);
    const double scale = c.alpha_phi * std::abs(s.trace()) + std::sqrt(s.j2()) + c.k_c;
    return yield_function(c, s) <= 1e-12 * scale;
  }
  const double q = std::sqrt(3.0 * s.j2());
  return q <= krieg_yield_stress(std::get<Krieg>(m.model), -s.mean()) * (1.0 + 1e-12);
}

K0Range admissible_k0(const Material& m) {
  return k0_range(cone_slope(m));
}

double friction_angle_deg(const Material& m) {
  if (const auto* dp = std::get_if<DruckerPrager>(&m.model))
    return dp->friction_angle_deg;
  const double slope = std::sqrt(3.0 * std::max(std::get<Krieg>(m.model).a2, 0.0));
  return std::asin(std::min(3.0 * slope / (6.0 + slope), 1.0)) * 180.0 / std::numbers::pi;
}

double default_k0(const Material& m) {
  const double jaky = 1.0 - std::sin(friction_angle_deg(m) * std::numbers::pi / 180.0);
  const K0Range inner = k0_range(0.9 * cone_slope(m));
  return std::clamp(jaky, inner.min, inner.max);
}

}  // namespace grainflow::sph
