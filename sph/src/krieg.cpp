#include "grainflow/sph/krieg.h"

#include <algorithm>
#include <cmath>

namespace grainflow::sph {

double krieg_loading_pressure(const Krieg& m, const Elastic& e, double compressive_strain) {
  const auto& xs = m.curve_strain;
  const auto& ps = m.curve_pressure;
  if (xs.size() < 2)
    return e.bulk_modulus * compressive_strain;
  std::size_t k = 1;
  while (k + 1 < xs.size() && compressive_strain > xs[k])
    ++k;
  const double slope = (ps[k] - ps[k - 1]) / (xs[k] - xs[k - 1]);
  return ps[k - 1] + slope * (compressive_strain - xs[k - 1]);
}

double krieg_loading_strain(const Krieg& m, const Elastic& e, double pressure) {
  const auto& xs = m.curve_strain;
  const auto& ps = m.curve_pressure;
  if (xs.size() < 2)
    return pressure / e.bulk_modulus;
  std::size_t k = 1;
  while (k + 1 < ps.size() && pressure > ps[k])
    ++k;
  const double slope = (ps[k] - ps[k - 1]) / (xs[k] - xs[k - 1]);
  return xs[k - 1] + (pressure - ps[k - 1]) / slope;
}

double krieg_yield_stress(const Krieg& m, double pressure) {
  // The quadratic term would give strength in tension; the model has none beyond a0, a1.
  const double pc = std::max(pressure, 0.0);
  const double bracket = m.a0 + m.a1 * pressure + m.a2 * pc * pc;
  return bracket > 0.0 ? std::sqrt(3.0 * bracket) : 0.0;
}

namespace {

// The volumetric strain at which the unloading line from the most compressed state
// (pressure p_curve there) reaches the pressure p.
double unloading_strain(const KriegState& state, double p_curve, double p, double k) {
  return state.volumetric_strain_min + (p_curve - p) / k;
}

}  // namespace

void krieg_release(const Krieg& m, const Elastic& e, KriegState& state) {
  const double p_curve = krieg_loading_pressure(m, e, -state.volumetric_strain_min);
  state.volumetric_strain = unloading_strain(state, p_curve, 0.0, e.bulk_modulus);
}

double krieg_update(const Krieg& m, const Elastic& e, const Deformation& d, double dt,
                    KriegState& state, Stress& s) {
  state.volumetric_strain += d.volumetric() * dt;
  state.volumetric_strain_min = std::min(state.volumetric_strain_min, state.volumetric_strain);
  const double k = e.bulk_modulus, g = e.shear_modulus;
  const double p_curve = krieg_loading_pressure(m, e, -state.volumetric_strain_min);
  double p = p_curve - k * (state.volumetric_strain - state.volumetric_strain_min);

  const double m_old = s.mean();
  const Stress rot = jaumann_rotation(s, d);
  const double ev3 = d.volumetric() / 3.0;
  Stress dev{s.xx - m_old + dt * (rot.xx + 2.0 * g * (d.dxx - ev3)),
             s.yy - m_old + dt * (rot.yy + 2.0 * g * (d.dyy - ev3)),
             s.xy + dt * (rot.xy + 2.0 * g * d.dxy),
             s.zz - m_old + dt * (rot.zz + 2.0 * g * (d.dzz - ev3)),
             s.xz + dt * (rot.xz + 2.0 * g * d.dxz),
             s.yz + dt * (rot.yz + 2.0 * g * d.dyz)};
  double plastic = 0.0;
  if (p < -m.tension_cutoff) {
    // An opening (loss of contact) is not stored as elastic strain: the strain is reset
    // to the one that gives the cut-off pressure, so the material recompacts at once.
    p = -m.tension_cutoff;
    state.volumetric_strain = unloading_strain(state, p_curve, p, k);
    dev = Stress{};
  } else {
    const double j2 = dev.j2();
    const double q = std::sqrt(3.0 * j2);
    const double qy = krieg_yield_stress(m, p);
    if (q > qy) {
      const double r = qy / q;
      dev = dev * r;
      plastic = (1.0 - r) * std::sqrt(j2) / (std::sqrt(3.0) * g);
    }
  }
  s = Stress{dev.xx - p, dev.yy - p, dev.xy, dev.zz - p, dev.xz, dev.yz};
  return plastic;
}

}  // namespace grainflow::sph
