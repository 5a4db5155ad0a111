#pragma once
// Smoothing kernels W(r, h) and their radial derivative dW/dr.
//
// Cubic B-spline: thesis eq. 4.8 (Monaghan & Lattanzio 1985), R = r/h,
//   W = α_d (2/3 − R² + R³/2) for 0 ≤ R < 1, α_d (2 − R)³/6 for 1 ≤ R < 2, 0 beyond,
//   α_d = 1/h, 15/(7πh²), 3/(2πh³) in 1, 2, 3 dimensions.
// Wendland C2 (Wendland 1995; Dehnen & Aly 2012), support 2h as well, q = r/h:
//   1-D  W = 5/(8h) (1 − q/2)³ (1.5q + 1)
//   2-D  W = 7/(4πh²) (1 − q/2)⁴ (2q + 1),  3-D the same with 21/(16πh³).
// The gradient is ∇ᵢWᵢⱼ = (xᵢ − xⱼ)/rᵢⱼ · dW/dr (thesis eq. 4.14).
//
// Threading: a Kernel is an immutable value; the functions are pure.

#include <cmath>
#include <cstddef>
#include <numbers>
#include <stdexcept>

namespace grainflow::sph {

enum class KernelType { cubic_spline, wendland_c2 };

struct Kernel {
  KernelType type = KernelType::cubic_spline;
  int dim = 2;
  double h = 1.0;      // smoothing length [m]
  double alpha = 0.0;  // normalisation α_d
  double inv_h = 1.0;
  double support() const { return 2.0 * h; }
};

inline Kernel make_kernel(KernelType type, int dim, double h) {
  if (dim < 1 || dim > 3 || !(h > 0.0))
    throw std::invalid_argument("make_kernel: dim 1..3, h > 0");
  Kernel k{type, dim, h, 0.0, 1.0 / h};
  const double pi = std::numbers::pi;
  if (type == KernelType::cubic_spline) {
    const double a[3] = {1.0 / h, 15.0 / (7.0 * pi * h * h), 3.0 / (2.0 * pi * h * h * h)};
    k.alpha = a[dim - 1];
  } else {
    const double a[3] = {5.0 / (8.0 * h), 7.0 / (4.0 * pi * h * h), 21.0 / (16.0 * pi * h * h * h)};
    k.alpha = a[dim - 1];
  }
  return k;
}

inline double kernel_value(const Kernel& k, double r) {
  const double q = r * k.inv_h;
  if (q >= 2.0)
    return 0.0;
  if (k.type == KernelType::cubic_spline) {
    if (q < 1.0)
      return k.alpha * (2.0 / 3.0 - q * q + 0.5 * q * q * q);
    const double t = 2.0 - q;
    return k.alpha * t * t * t / 6.0;
  }
  const double t = 1.0 - 0.5 * q;
  if (k.dim == 1)
    return k.alpha * t * t * t * (1.5 * q + 1.0);
  return k.alpha * t * t * t * t * (2.0 * q + 1.0);
}

// dW/dr (negative inside the support).
inline double kernel_derivative(const Kernel& k, double r) {
  const double q = r * k.inv_h;
  if (q >= 2.0)
    return 0.0;
  if (k.type == KernelType::cubic_spline) {
    if (q < 1.0)
      return k.alpha * (-2.0 * q + 1.5 * q * q) * k.inv_h;
    const double t = 2.0 - q;
    return -0.5 * k.alpha * t * t * k.inv_h;
  }
  const double t = 1.0 - 0.5 * q;
  if (k.dim == 1)
    return -3.0 * k.alpha * q * t * t * k.inv_h;
  return -5.0 * k.alpha * q * t * t * t * k.inv_h;
}

namespace detail {

// W and F for n values of r² in w (W back into w), F handed to apply(m, F): one loop
// body for the 2-D and 3-D gradients and the 3-D factor rows, so that they cannot drift
// apart (apply is inlined; the loop stays branch-free).
template <class Apply>
inline void kernel_factors_with(const Kernel& k, std::size_t n, double* w, Apply&& apply) {
  const double a = k.alpha, ih = k.inv_h, ih2 = ih * ih;
  if (k.type == KernelType::cubic_spline) {
    for (std::size_t m = 0; m < n; ++m) {
      const double r = std::sqrt(w[m]), q = r * ih, t = 2.0 - q;
      const bool inner = q < 1.0;
      const double w_in = a * (2.0 / 3.0 - q * q + 0.5 * q * q * q);
      const double w_out = a * (1.0 / 6.0) * t * t * t;
      const double f_in = a * (1.5 * q - 2.0) * ih2;
      const double f_out = -0.5 * a * ih * t * t / (inner ? 1.0 : r);
      const double f = inner ? f_in : f_out;
      w[m] = inner ? w_in : w_out;
      apply(m, f);
    }
    return;
  }
  const bool one_d = k.dim == 1;
  for (std::size_t m = 0; m < n; ++m) {
    const double q = std::sqrt(w[m]) * ih, t = 1.0 - 0.5 * q;
    const double f = one_d ? -3.0 * a * ih2 * t * t : -5.0 * a * ih2 * t * t * t;
    w[m] = one_d ? a * t * t * t * (1.5 * q + 1.0) : a * t * t * t * t * (2.0 * q + 1.0);
    apply(m, f);
  }
}

}  // namespace detail

// W and the gradient factor F = (dW/dr)/r, so that ∇ᵢWᵢⱼ = F xᵢⱼ, for n neighbours within
// the support: on entry w[m] holds r², gx[m] and gy[m] the components of xᵢⱼ; on return
// w[m] = W, gx[m] and gy[m] those of ∇ᵢWᵢⱼ. Without branches, so that the loop runs in
// vector registers; F needs no division inside R < 1 (cubic spline) or anywhere
// (Wendland C2), and is finite at r = 0.
inline void kernel_terms(const Kernel& k, std::size_t n, double* w, double* gx, double* gy) {
  detail::kernel_factors_with(k, n, w, [&](std::size_t m, double f) {
    gx[m] *= f;
    gy[m] *= f;
  });
}

// The same in 3-D: gz[m] holds the third component of xᵢⱼ on entry, of ∇ᵢWᵢⱼ on return.
inline void kernel_terms(const Kernel& k, std::size_t n, double* w, double* gx, double* gy,
                         double* gz) {
  detail::kernel_factors_with(k, n, w, [&](std::size_t m, double f) {
    gx[m] *= f;
    gy[m] *= f;
    gz[m] *= f;
  });
}

// W and F alone, for rows that keep F and recompute ∇ᵢWᵢⱼ = F xᵢⱼ from the positions
// where they are summed (the same product, so the same bits as kernel_terms): on entry
// w[m] holds r², on return W, and f[m] holds F.
inline void kernel_factors(const Kernel& k, std::size_t n, double* w, double* f) {
  detail::kernel_factors_with(k, n, w, [&](std::size_t m, double fm) { f[m] = fm; });
}

}  // namespace grainflow::sph
