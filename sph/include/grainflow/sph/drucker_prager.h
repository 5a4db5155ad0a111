#pragma once
// Linear elasticity with Drucker–Prager plasticity for cohesive-frictional granular
// material, as formulated for SPH by Bui, Fukagawa, Sako & Ohno (2008), Int. J. Numer.
// Anal. Meth. Geomech. 32:1537–1570.
//
// Matched to Mohr–Coulomb in plane strain by default (Bui et al. 2008, eq. 3.14):
//   α_φ = tan φ / √(9 + 12 tan²φ),  k_c = 3c / √(9 + 12 tan²φ),  α_ψ likewise with ψ;
// the triaxial cones on request (DruckerPragerCone).
// Yield function (tension positive): f = α_φ I₁ + √J₂ − k_c.
// Plastic multiplier rate (eq. 3.12):
//   λ̇ = (3α_φ K ε̇_v + (G/√J₂) s:ε̇) / (9 α_φ α_ψ K + G),
// plastic stress rate λ̇ (3 α_ψ K I + G s/√J₂).
// Return mapping after each update (eqs. 3.17–3.19): tension cut-off where
// −α_φ I₁ + k_c < 0 (normal stresses shifted by (I₁ − k_c/α_φ)/3), then the deviator
// scaled by (−α_φ I₁ + k_c)/√J₂ where √J₂ exceeds it.
//
// Threading: value types and pure functions.

#include "grainflow/sph/stress.h"

namespace grainflow::sph {

// The μ(I) rheology of dense granular flow (GDR MiDi 2004; Jop, Forterre & Pouliquen
// 2006, Nature 441:727): the friction coefficient grows with the inertial number
// I = γ̇ d / √(p/ρ_s) from its quasi-static value μ_s = tan φ,
//   μ(I) = μ_s + Δμ / (I₀/I + 1),
// γ̇ = √(2 ė:ė) the deviatoric shear rate, p = −I₁/3 the pressure, d the grain diameter,
// ρ_s the grains' density. Jop et al.'s glass beads: Δμ = 0.26, I₀ = 0.279. A pressure
// ≤ 0 (a grain at the free surface) takes μ_s + Δμ. Δμ = 0 switches it off.
struct MuI {
  double delta_mu = 0.0;        // μ₂ − μ_s
  double i0 = 0.279;            // I₀
  double grain_diameter = 0.0;  // d [m]
  double grain_density = 0.0;   // ρ_s [kg/m³]
};

// Which Drucker–Prager cone stands for the Mohr–Coulomb φ, c (tension positive,
// f = α I₁ + √J₂ − k):
//   plane_strain: α = tan φ/√(9 + 12 tan²φ), k = 3c/√(9 + 12 tan²φ) (Bui et al. 2008,
//     eq. 3.14): the same collapse load as Mohr–Coulomb in plane strain, and the cone
//     inscribed in its hexagon (the weakest of the three);
//   triaxial_compression: α = 2 sin φ/(√3 (3 − sin φ)), k = 6c cos φ/(√3 (3 − sin φ)),
//     the outer cone through Mohr–Coulomb's compression meridian, q = 6 sin φ/(3 − sin φ) p
//     (1.2 p at 30°, against 0.83 p for plane_strain);
//   triaxial_extension: the inner cone through the extension meridian, 3 + sin φ.
enum class DruckerPragerCone { plane_strain, triaxial_compression, triaxial_extension };

struct DruckerPrager {
  double friction_angle_deg = 30.0;  // φ, in [0, 90)
  double dilatancy_angle_deg = 0.0;  // ψ, in [0, φ]
  double cohesion = 0.0;             // c [Pa]
  MuI mu_i;                          // rate dependence of the friction (off by default)
  DruckerPragerCone cone = DruckerPragerCone::plane_strain;
};

struct DruckerPragerCoefficients {
  double alpha_phi = 0.0, alpha_psi = 0.0, k_c = 0.0;
};

// α_φ, α_ψ and k_c of dp's cone (DruckerPragerCone).
DruckerPragerCoefficients cone_coefficients(const DruckerPrager& dp);

// The coefficients at the friction μ(I) of the current strain rate and stress (MuI);
// the quasi-static ones where μ(I) is off.
DruckerPragerCoefficients rate_coefficients(const DruckerPrager& dp,
                                            const DruckerPragerCoefficients& static_coefficients,
                                            const Deformation& d, const Stress& s);

// f = α_φ I₁ + √J₂ − k_c (> 0 outside the surface).
double yield_function(const DruckerPragerCoefficients& c, const Stress& s);

struct ReturnMapResult {
  bool tension_cut = false;
  bool scaled = false;
  double plastic_strain = 0.0;  // equivalent plastic strain of the deviator scaling
};

// Brings s back onto or inside the yield surface; a state inside is left untouched.
ReturnMapResult return_map(const DruckerPragerCoefficients& c, const Elastic& e, Stress& s);

// One explicit stress update over dt: elastic Jaumann rate minus the plastic rate
// (when the current state is on the surface and loading), then return_map.
// Returns the increment of accumulated equivalent plastic strain.
double drucker_prager_update(const DruckerPragerCoefficients& c, const Elastic& e,
                             const Deformation& d, double dt, Stress& s);

}  // namespace grainflow::sph
