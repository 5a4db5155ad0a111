#pragma once
// A granular material: its initial bulk density, elastic moduli and one plastic model.
// The models are plain value types (drucker_prager.h, krieg.h); a std::variant picks one.
//
// Stiffness scaling: K and G (and the pressures of a Krieg loading curve) are multiplied
// by stiffness_scale before the run. The elastic wave speed, and with it the stable time
// step, changes by √stiffness_scale; strength parameters (φ, c, a₀…a₂) are unchanged.
// Elastic strains grow by 1/stiffness_scale, which is harmless for flows whose elastic
// strain stays small (see docs/sph.md for the measured effect).

#include <string>
#include <variant>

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

// √((K + 4G/3)/ρ₀), the elastic wave speed of the CFL condition.
double sound_speed(const Material& m);

}  // namespace grainflow::sph
