#pragma once
// Small tensors of the stress update: the symmetric Cauchy stress (all six components;
// xz and yz stay 0 in 2-D, where zz is the out-of-plane or hoop component), invariants,
// and the elastic Jaumann stress rate.
//
// Jaumann rate (Bui et al. 2008, eq. 3.3; Gray, Monaghan & Swift 2001):
//   dσ/dt = ω·σ − σ·ω + 2G ė + K ε̇_v I,  ω = (L − Lᵀ)/2, ε̇ = (L + Lᵀ)/2,
// ė the deviator of the 3-D strain rate. The out-of-plane normal strain rate ε̇_zz is 0
// in plane strain; in axisymmetry (x = r, y = z) the zz component is the hoop direction
// θθ, with ε̇_θθ = v_r / r, and carries no spin. In 3-D every component is free.
// The 3-D terms are added after the 2-D ones, so that where they are 0 the 2-D
// arithmetic, and its bits, are unchanged.
//
// Threading: value types and pure functions.

#include <Eigen/Core>
#include <cmath>

namespace grainflow::sph {

struct Stress {
  double xx = 0.0, yy = 0.0, xy = 0.0, zz = 0.0;  // [Pa], tension positive
  double xz = 0.0, yz = 0.0;                      // 3-D only

  double trace() const { return xx + yy + zz; }  // I₁
  double mean() const { return trace() / 3.0; }
  // Second invariant of the deviator, J₂ = s:s / 2.
  double j2() const {
    const double m = mean();
    const double dx = xx - m, dy = yy - m, dz = zz - m;
    return 0.5 * (dx * dx + dy * dy + dz * dz) + xy * xy + (xz * xz + yz * yz);
  }
  Stress operator+(const Stress& o) const {
    return {xx + o.xx, yy + o.yy, xy + o.xy, zz + o.zz, xz + o.xz, yz + o.yz};
  }
  Stress operator*(double s) const { return {xx * s, yy * s, xy * s, zz * s, xz * s, yz * s}; }
};

struct Elastic {
  double bulk_modulus = 15e6;  // K [Pa]
  double shear_modulus = 7e6;  // G [Pa]
  // P-wave modulus K + 4G/3, whose square root over ρ is the CFL sound speed.
  double p_wave_modulus() const { return bulk_modulus + 4.0 * shear_modulus / 3.0; }
  double poisson_ratio() const {
    return (3.0 * bulk_modulus - 2.0 * shear_modulus) /
           (2.0 * (3.0 * bulk_modulus + shear_modulus));
  }
};

using VelocityGradient = Eigen::Matrix2d;    // L(α, β) = ∂v_α/∂x_β
using VelocityGradient3 = Eigen::Matrix3d;

// Strain rate ε̇ = sym(L) with the out-of-plane (hoop) dzz, and the spin components
// ω_αβ = (∂v_α/∂x_β − ∂v_β/∂x_α)/2 (ω_xy is `spin`).
struct Deformation {
  double dxx = 0.0, dyy = 0.0, dxy = 0.0;
  double spin = 0.0;
  double dzz = 0.0;  // 0 in plane strain, v_r / r in axisymmetry
  double dxz = 0.0, dyz = 0.0, spin_xz = 0.0, spin_yz = 0.0;  // 3-D only
  double volumetric() const { return dxx + dyy + dzz; }
};

inline Deformation deformation(const VelocityGradient& l) {
  return {l(0, 0), l(1, 1), 0.5 * (l(0, 1) + l(1, 0)), 0.5 * (l(0, 1) - l(1, 0))};
}

inline Deformation deformation(const VelocityGradient3& l) {
  return {l(0, 0),
          l(1, 1),
          0.5 * (l(0, 1) + l(1, 0)),
          0.5 * (l(0, 1) - l(1, 0)),
          l(2, 2),
          0.5 * (l(0, 2) + l(2, 0)),
          0.5 * (l(1, 2) + l(2, 1)),
          0.5 * (l(0, 2) - l(2, 0)),
          0.5 * (l(1, 2) - l(2, 1))};
}

// The rotation part ω·σ − σ·ω of the Jaumann rate (with ω_xz = a, ω_yz = b, ω_xy = w:
// R_xx = 2(w σxy + a σxz), R_yy = 2(b σyz − w σxy), R_zz = −2(a σxz + b σyz),
// R_xy = w(σyy − σxx) + a σyz + b σxz, R_xz = a(σzz − σxx) + w σyz − b σxy,
// R_yz = b(σzz − σyy) − w σxz − a σxy).
inline Stress jaumann_rotation(const Stress& s, const Deformation& d) {
  const double w = d.spin, a = d.spin_xz, b = d.spin_yz;
  return {2.0 * s.xy * w + 2.0 * (a * s.xz),
          -2.0 * s.xy * w + 2.0 * (b * s.yz),
          w * (s.yy - s.xx) + (a * s.yz + b * s.xz),
          -2.0 * (a * s.xz + b * s.yz),
          a * (s.zz - s.xx) + w * s.yz - b * s.xy,
          b * (s.zz - s.yy) - w * s.xz - a * s.xy};
}

// Hooke's law in rate form: 2G ė + K ε̇_v I.
inline Stress elastic_rate(const Elastic& e, const Deformation& d) {
  const double ev = d.volumetric();
  const double g2 = 2.0 * e.shear_modulus, k = e.bulk_modulus;
  return {g2 * (d.dxx - ev / 3.0) + k * ev, g2 * (d.dyy - ev / 3.0) + k * ev, g2 * d.dxy,
          -g2 * ev / 3.0 + k * ev + g2 * d.dzz, g2 * d.dxz, g2 * d.dyz};
}

}  // namespace grainflow::sph
