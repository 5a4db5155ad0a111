#pragma once
// A granular material: its initial bulk density, elastic moduli and one plastic model.
// The models are plain value types (drucker_prager.h, krieg.h); a std::variant picks one,
// and the functions below are the one interface the solver and the scenarios use: read
// from the configuration, scaled stiffness, sound speed, the stress update of one
// particle (the variant visited once per particle), the release of a free grain.
//
// Stiffness scaling: K and G (and the pressures of a Krieg loading curve) are multiplied
// by stiffness_scale before the run. The elastic wave speed, and with it the stable time
// step, changes by √stiffness_scale; strength parameters (φ, c, a₀…a₂) are unchanged.
// Elastic strains grow by 1/stiffness_scale, which is harmless for flows whose elastic
// strain stays small (see docs/sph.md for the measured effect).

#include <string>
#include <variant>

#include "grainflow/common/config.h"

#include "grainflow/sph/drucker_prager.h"
#include "grainflow/sph/krieg.h"
#include "grainflow/sph/stress.h"

namespace grainflow::sph {

struct Material {
  std::string name = "material";
  double density = 1540.0;  // initial bulk density ρ₀ [kg/m³]
  Elastic elastic;
  // Of the grains themselves, for the gas phase (gas.h); 0 where not given.
  double grain_density = 0.0;   // [kg/m³]
  double grain_diameter = 0.0;  // median d₅₀ [m]
  std::variant<DruckerPrager, Krieg> model = DruckerPrager{};
};

// The material with K, G (and the Krieg curve pressures) multiplied by `scale`.
Material scaled_material(const Material& m, double scale);

// The material of the material.* keys, stiffness-scaled (material.stiffness_scale): a
// ConfigError names the key of a missing or inconsistent parameter.
Material material_from_config(const config::Config& c);

// What a particle's material remembers besides its stress.
struct MaterialState {
  double volumetric_strain = 0.0;      // accumulated ε_v, tension positive
  double volumetric_strain_min = 0.0;  // most compressive ε_v reached (Krieg model)
  double plastic_strain = 0.0;         // accumulated equivalent plastic strain
};

// One explicit stress update over dt with the deformation rate d: the Drucker–Prager
// update at the friction of the rate (static_coefficients: cone_coefficients of
// the model, cached by the caller), or the Krieg update.
void update_stress(const Material& m, const DruckerPragerCoefficients& static_coefficients,
                   const Deformation& d, double dt, MaterialState& state, Stress& s);

// A free grain (solver.h) carries no stress; a Krieg grain's volumetric strain moves to
// zero pressure on its unloading line.
void release_stress(const Material& m, MaterialState& state, Stress& s);

// √((K + 4G/3)/ρ₀), the elastic wave speed of the CFL condition.
double sound_speed(const Material& m);

// Whether a stress lies on or inside the material's yield surface.
bool admits(const Material& m, const Stress& s);

// Geostatic stress σ_xx = σ_zz = K₀ σ_yy, σ_yy = −ρ g depth. Without cohesion (a₀ = a₁ = 0
// for the Krieg model) both yield surfaces are cones q ≤ 3b p through the origin, so
// whether the state is admitted depends on K₀ alone: q/p = 3 |1 − K₀|/(1 + 2K₀) ≤ 3b gives
// (1 − b)/(1 + 2b) ≤ K₀ ≤ (1 + b)/(1 − 2b), with b = √3 α_φ for Drucker–Prager (the
// plane-strain matching of drucker_prager.h) and b = √(a₂/3) for the Krieg model.
// Cohesion and a₀, a₁ > 0 only widen the range.
struct K0Range {
  double min = 0.0, max = 0.0;  // max is infinite where the cone admits any K₀ above min
};
K0Range admissible_k0(const Material& m);

// The friction angle φ the material's cone stands for: Drucker–Prager's own; for the
// Krieg model the Mohr–Coulomb angle of the same slope in triaxial compression,
// sin φ = 3M/(6 + M) with M = √(3a₂).
double friction_angle_deg(const Material& m);

// The K₀ a geostatic state starts with by default: Jaky's 1 − sin φ for soil at rest
// (Jaky 1944), moved into the cone where it lies outside it, to 90 % of the cone's
// half-opening so that the first steps' small stress changes stay elastic. (The elastic
// ν/(1 − ν) of the moduli, used before, lies outside the cone for φ < 34.5° at ν = 0.3.)
double default_k0(const Material& m);

}  // namespace grainflow::sph
