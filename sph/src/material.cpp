#include "grainflow/sph/material.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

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
    return std::sqrt(3.0) * cone_coefficients(*dp).alpha_phi;
  return std::sqrt(std::max(std::get<Krieg>(m.model).a2, 0.0) / 3.0);
}

K0Range k0_range(double b) {
  const double inf = std::numeric_limits<double>::infinity();
  return {(1.0 - b) / (1.0 + 2.0 * b), 2.0 * b < 1.0 ? (1.0 + b) / (1.0 - 2.0 * b) : inf};
}

}  // namespace

bool admits(const Material& m, const Stress& s) {
  if (const auto* dp = std::get_if<DruckerPrager>(&m.model)) {
    const DruckerPragerCoefficients c = cone_coefficients(*dp);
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


Material material_from_config(const config::Config& c) {
  Material m;
  m.name = c.string("material.name");
  m.density = c.real("material.density");
  m.elastic = {c.real("material.bulk_modulus"), c.real("material.shear_modulus")};
  if (c.has("material.grain_density"))
    m.grain_density = c.real("material.grain_density");
  if (c.has("material.grain_diameter"))
    m.grain_diameter = c.real("material.grain_diameter");
  if (c.boolean("gas.enabled")) {
    if (!c.has("material.grain_density") || !c.has("material.grain_diameter"))
      c.fail("gas.enabled",
             "the gas phase needs material.grain_density and material.grain_diameter");
    if (!(m.grain_density > m.density))
      c.fail("material.grain_density", "must exceed material.density (the bulk density)");
    if (!(m.grain_diameter > 0.0))
      c.fail("material.grain_diameter", "must be > 0");
  }
  if (c.string("material.model") == "drucker_prager") {
    if (!c.has("material.friction_angle"))
      c.fail("material.model", "material.friction_angle is required by the Drucker-Prager model");
    DruckerPrager dp;
    dp.friction_angle_deg = c.real("material.friction_angle");
    if (dp.friction_angle_deg >= 90.0)
      c.fail("material.friction_angle", "must be below 90 degrees");
    dp.dilatancy_angle_deg = c.real("material.dilatancy_angle");
    if (dp.dilatancy_angle_deg > dp.friction_angle_deg)
      c.fail("material.dilatancy_angle", "must not exceed material.friction_angle");
    dp.cohesion = c.real("material.cohesion");
    const std::string cone = c.string("material.cone");
    dp.cone = cone == "triaxial_compression" ? DruckerPragerCone::triaxial_compression
              : cone == "triaxial_extension" ? DruckerPragerCone::triaxial_extension
                                             : DruckerPragerCone::plane_strain;
    dp.mu_i.delta_mu = c.real("material.mu_i_delta");
    dp.mu_i.i0 = c.real("material.mu_i_i0");
    if (dp.mu_i.delta_mu > 0.0) {
      if (!c.has("material.grain_density") || !c.has("material.grain_diameter") ||
          !(m.grain_diameter > 0.0) || !(m.grain_density > 0.0))
        c.fail("material.mu_i_delta",
               "the mu(I) rheology needs material.grain_diameter and material.grain_density");
      dp.mu_i.grain_diameter = m.grain_diameter;
      dp.mu_i.grain_density = m.grain_density;
    }
    m.model = dp;
  } else {
    Krieg k;
    for (const char* key : {"material.a0", "material.a1", "material.a2"})
      if (!c.has(key))
        c.fail("material.model", std::string(key) + " is required by the Krieg model");
    k.a0 = c.real("material.a0");
    k.a1 = c.real("material.a1");
    k.a2 = c.real("material.a2");
    if (k.a2 < 0.0 || (k.a0 <= 0.0 && k.a1 <= 0.0 && k.a2 <= 0.0))
      c.fail("material.a2", "the yield function needs a0, a1 or a2 > 0 (and a2 >= 0)");
    k.tension_cutoff = c.real("material.tension_cutoff");
    if (c.has("material.curve_strain") != c.has("material.curve_pressure"))
      c.fail(c.has("material.curve_strain") ? "material.curve_strain" : "material.curve_pressure",
             "material.curve_strain and material.curve_pressure go together");
    if (c.has("material.curve_strain")) {
      k.curve_strain = c.reals("material.curve_strain");
      k.curve_pressure = c.reals("material.curve_pressure");
      if (k.curve_strain.size() != k.curve_pressure.size() || k.curve_strain.size() < 2)
        c.fail("material.curve_pressure", "needs as many points as material.curve_strain (>= 2)");
      if (k.curve_strain[0] != 0.0 || k.curve_pressure[0] != 0.0)
        c.fail("material.curve_strain", "the loading curve starts at (0, 0)");
      for (std::size_t i = 1; i < k.curve_strain.size(); ++i)
        if (!(k.curve_strain[i] > k.curve_strain[i - 1]) ||
            !(k.curve_pressure[i] > k.curve_pressure[i - 1]))
          c.fail("material.curve_strain", "strain and pressure points must increase");
    }
    m.model = k;
  }
  return scaled_material(m, c.real("material.stiffness_scale"));
}

void update_stress(const Material& m, const DruckerPragerCoefficients& static_coefficients,
                   const Deformation& d, double dt, MaterialState& state, Stress& s) {
  double plastic = 0.0;
  if (const auto* krieg = std::get_if<Krieg>(&m.model)) {
    KriegState st{state.volumetric_strain, state.volumetric_strain_min};
    plastic = krieg_update(*krieg, m.elastic, d, dt, st, s);
    state.volumetric_strain = st.volumetric_strain;
    state.volumetric_strain_min = st.volumetric_strain_min;
  } else {
    const DruckerPragerCoefficients c =
        rate_coefficients(std::get<DruckerPrager>(m.model), static_coefficients, d, s);
    plastic = drucker_prager_update(c, m.elastic, d, dt, s);
    state.volumetric_strain += d.volumetric() * dt;
    state.volumetric_strain_min = std::min(state.volumetric_strain_min, state.volumetric_strain);
  }
  state.plastic_strain += plastic;
}

void release_stress(const Material& m, MaterialState& state, Stress& s) {
  s = Stress{};
  if (const auto* krieg = std::get_if<Krieg>(&m.model)) {
    KriegState st{state.volumetric_strain, state.volumetric_strain_min};
    krieg_release(*krieg, m.elastic, st);
    state.volumetric_strain = st.volumetric_strain;
  }
}

}  // namespace grainflow::sph
