// Drucker–Prager return mapping (Bui et al. 2008): outside → on the surface, inside
// untouched, tension cut-off; the plane-strain Mohr–Coulomb matching and the triaxial cones.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "grainflow/sph/drucker_prager.h"

using namespace grainflow::sph;

TEST_CASE("plane-strain Mohr-Coulomb matching coefficients", "[sph][drucker_prager]") {
  const auto c = cone_coefficients({30.0, 10.0, 5000.0, {}});
  const double t = std::tan(30.0 * std::numbers::pi / 180.0);
  CHECK(c.alpha_phi == Approx(t / std::sqrt(9.0 + 12.0 * t * t)));
  CHECK(c.k_c == Approx(3.0 * 5000.0 / std::sqrt(9.0 + 12.0 * t * t)));
  const double ts = std::tan(10.0 * std::numbers::pi / 180.0);
  CHECK(c.alpha_psi == Approx(ts / std::sqrt(9.0 + 12.0 * ts * ts)));
}

TEST_CASE("the triaxial cones pass through Mohr-Coulomb's meridians", "[sph][drucker_prager]") {
  // Mohr-Coulomb at failure, compression positive: σ₁ = N σ₃ + 2c √N, N = (1 + sin φ)/(1 - sin φ).
  for (const double phi : {25.0, 30.0, 40.0}) {
    const double sin_phi = std::sin(phi * std::numbers::pi / 180.0);
    const double n = (1.0 + sin_phi) / (1.0 - sin_phi), c = 3000.0, minor = 40e3;
    const double major = n * minor + 2.0 * c * std::sqrt(n);
    INFO("phi = " << phi);
    // Triaxial compression: one major, two equal minor principal stresses.
    DruckerPrager dp{phi, 0.0, c, {}, DruckerPragerCone::triaxial_compression};
    CHECK(yield_function(cone_coefficients(dp), Stress{-minor, -major, 0.0, -minor}) ==
          Approx(0.0).margin(1e-6 * major));
    // Triaxial extension: two equal major, one minor.
    dp.cone = DruckerPragerCone::triaxial_extension;
    CHECK(yield_function(cone_coefficients(dp), Stress{-major, -minor, 0.0, -major}) ==
          Approx(0.0).margin(1e-6 * major));
    // Without cohesion the compression cone is q = 6 sin φ/(3 - sin φ) p (q = √(3 J₂)).
    dp = {phi, 0.0, 0.0, {}, DruckerPragerCone::triaxial_compression};
    const DruckerPragerCoefficients k = cone_coefficients(dp);
    CHECK(3.0 * std::sqrt(3.0) * k.alpha_phi == Approx(6.0 * sin_phi / (3.0 - sin_phi)));
    // The plane-strain match is the cone inscribed in Mohr-Coulomb's hexagon,
    // α = sin φ/(√3 √(3 + sin²φ)), inside both triaxial cones.
    const double plane = cone_coefficients({phi, 0.0, 0.0, {}}).alpha_phi;
    CHECK(plane == Approx(sin_phi / (std::sqrt(3.0) * std::sqrt(3.0 + sin_phi * sin_phi))));
    dp.cone = DruckerPragerCone::triaxial_extension;
    CHECK(plane < cone_coefficients(dp).alpha_phi);
    CHECK(cone_coefficients(dp).alpha_phi < k.alpha_phi);
  }
}

TEST_CASE("return mapping", "[sph][drucker_prager]") {
  const Elastic e{15e6, 7e6};
  const auto c = cone_coefficients({30.0, 0.0, 2000.0, {}});

  SECTION("a state outside lands on the surface with its mean stress kept") {
    Stress s{-10e3, -50e3, 20e3, -30e3};
    REQUIRE(yield_function(c, s) > 0.0);
    const double mean = s.mean();
    const auto r = return_map(c, e, s);
    CHECK(r.scaled);
    CHECK_FALSE(r.tension_cut);
    CHECK(std::abs(yield_function(c, s)) < 1e-9 * 50e3);
    CHECK(s.mean() == Approx(mean));
    CHECK(r.plastic_strain > 0.0);
  }
  SECTION("a state inside is untouched") {
    Stress s{-40e3, -50e3, 2e3, -45e3};
    REQUIRE(yield_function(c, s) < 0.0);
    const Stress before = s;
    const auto r = return_map(c, e, s);
    CHECK_FALSE(r.scaled);
    CHECK_FALSE(r.tension_cut);
    CHECK(s.xx == before.xx);
    CHECK(s.yy == before.yy);
    CHECK(s.xy == before.xy);
    CHECK(s.zz == before.zz);
  }
  SECTION("tension beyond the apex is cut back to the apex") {
    Stress s{30e3, 10e3, 5e3, 20e3};
    const auto r = return_map(c, e, s);
    CHECK(r.tension_cut);
    CHECK(s.trace() == Approx(c.k_c / c.alpha_phi));
    CHECK(std::sqrt(s.j2()) < 1e-9 * 30e3);
  }
  SECTION("cohesionless material carries no tension") {
    const auto c0 = cone_coefficients({35.0, 0.0, 0.0, {}});
    Stress s{1e3, -2e3, 0.0, 5e2};
    return_map(c0, e, s);
    CHECK(s.trace() <= 1e-9);
    CHECK(yield_function(c0, s) <= 1e-9);
  }
}

TEST_CASE("simple shear reaches the Mohr-Coulomb limit and stays there", "[sph][drucker_prager]") {
  // Plane-strain simple shear under a fixed confining stress: the plastic flow keeps the
  // state on the surface, and the shear stress saturates at √J₂ = −α_φ I₁ + k_c.
  const Elastic e{15e6, 7e6};
  const auto c = cone_coefficients({30.0, 0.0, 0.0, {}});
  Stress s{-100e3, -100e3, 0.0, -100e3};
  Deformation d{0.0, 0.0, 0.5, 0.5};  // ∂vx/∂y = 1 /s
  double plastic = 0.0;
  for (int k = 0; k < 2000; ++k)
    plastic += drucker_prager_update(c, e, d, 1e-5, s);
  CHECK(std::abs(yield_function(c, s)) < 1e-6 * 100e3);
  CHECK(std::sqrt(s.j2()) == Approx(-c.alpha_phi * s.trace()).epsilon(1e-6));
  CHECK(plastic > 0.0);
}

TEST_CASE("mu(I) raises the friction with the inertial number", "[sph][drucker_prager]") {
  // Jop, Forterre & Pouliquen (2006): μ = μ_s + Δμ / (I₀/I + 1), I = γ̇ d / √(p/ρ_s).
  DruckerPrager dp{30.0, 0.0, 0.0, {0.26, 0.279, 0.4e-3, 2650.0}};
  const DruckerPragerCoefficients still = cone_coefficients(dp);
  const Stress s{-150.0, -150.0, 0.0, -150.0};  // p = 150 Pa
  auto alpha_of = [](double mu) { return mu / std::sqrt(9.0 + 12.0 * mu * mu); };
  const double mu_s = std::tan(30.0 * std::numbers::pi / 180.0);
  // At rest: the quasi-static cone.
  CHECK(rate_coefficients(dp, still, Deformation{}, s).alpha_phi == still.alpha_phi);
  // Simple shear ∂vx/∂y = γ̇: √(2 ė:ė) = γ̇.
  for (double rate : {10.0, 100.0, 1000.0}) {
    const Deformation d{0.0, 0.0, 0.5 * rate, 0.5 * rate};
    const double inertial = rate * 0.4e-3 / std::sqrt(150.0 / 2650.0);
    const double mu = mu_s + 0.26 / (0.279 / inertial + 1.0);
    INFO("shear rate " << rate << " /s: I = " << inertial << ", mu = " << mu);
    CHECK(rate_coefficients(dp, still, d, s).alpha_phi == Approx(alpha_of(mu)).epsilon(1e-12));
  }
  // A particle without pressure takes μ_s + Δμ; with Δμ = 0 the static coefficients.
  const Deformation shear{0.0, 0.0, 5.0, 5.0};
  CHECK(rate_coefficients(dp, still, shear, Stress{}).alpha_phi ==
        Approx(alpha_of(mu_s + 0.26)).epsilon(1e-12));
  dp.mu_i.delta_mu = 0.0;
  CHECK(rate_coefficients(dp, still, shear, s).alpha_phi == still.alpha_phi);
}
