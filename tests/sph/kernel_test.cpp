// Kernel normalisation, partition of unity and gradient consistency (thesis eq. 4.8,
// 4.13–4.14) inside a regular lattice.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <vector>

#include "grainflow/sph/kernel.h"

using namespace grainflow::sph;

namespace {

// ∫ W dV by the midpoint rule in 1, 2 or 3 dimensions (radially in 2-D and 3-D).
double integral(const Kernel& k) {
  const int n = 20000;
  const double dr = k.support() / n;
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    const double r = (i + 0.5) * dr;
    const double shell = k.dim == 1   ? 2.0
                         : k.dim == 2 ? 2.0 * std::numbers::pi * r
                                      : 4.0 * std::numbers::pi * r * r;
    sum += kernel_value(k, r) * shell * dr;
  }
  return sum;
}

struct LatticeSums {
  double unity = 0.0;                         // Σ V W
  double grad_x = 0.0, grad_y = 0.0;          // Σ V ∇W
  double dxdx = 0.0, dxdy = 0.0, dydy = 0.0;  // Σ V (x_j − x_i) ⊗ ∇_i W
};

LatticeSums lattice_sums(const Kernel& k, double dx, double px, double py) {
  LatticeSums s;
  const double vol = dx * dx;
  for (int j = -10; j <= 10; ++j) {
    for (int i = -10; i <= 10; ++i) {
      const double xj = i * dx, yj = j * dx;
      const double rx = px - xj, ry = py - yj;
      const double r = std::sqrt(rx * rx + ry * ry);
      s.unity += vol * kernel_value(k, r);
      if (r <= 0.0)
        continue;
      const double f = kernel_derivative(k, r) / r;
      s.grad_x += vol * f * rx;
      s.grad_y += vol * f * ry;
      s.dxdx += vol * (xj - px) * f * rx;
      s.dxdy += vol * (xj - px) * f * ry;
      s.dydy += vol * (yj - py) * f * ry;
    }
  }
  return s;
}

}  // namespace

TEST_CASE("kernels integrate to one in 1, 2 and 3 dimensions", "[sph][kernel]") {
  for (KernelType type : {KernelType::cubic_spline, KernelType::wendland_c2})
    for (int dim = 1; dim <= 3; ++dim)
      CHECK(integral(make_kernel(type, dim, 0.37)) == Approx(1.0).epsilon(1e-4));
}

TEST_CASE("kernel derivative matches a finite difference", "[sph][kernel]") {
  for (KernelType type : {KernelType::cubic_spline, KernelType::wendland_c2}) {
    const Kernel k = make_kernel(type, 2, 1.0);
    for (double r = 0.05; r < 2.0; r += 0.1) {
      const double e = 1e-6;
      const double fd = (kernel_value(k, r + e) - kernel_value(k, r - e)) / (2 * e);
      CHECK(kernel_derivative(k, r) == Approx(fd).margin(1e-6));
    }
  }
}

TEST_CASE("partition of unity and gradient consistency on a lattice within 1 %", "[sph][kernel]") {
  // At the particles of a regular lattice (where the solver evaluates its sums), for the
  // smoothing lengths the solver is run with. Wendland C2 needs h/dx >= 1.5 for 1 %
  // (at 1.3 its gradient consistency is 2.6 % off); the cubic spline is within 1 % at
  // 1.2, 1.5 and 2.0 (1.05 % at 1.3).
  const double dx = 0.002;
  struct Case {
    KernelType type;
    double h_factor;
  };
  for (Case c : {Case{KernelType::cubic_spline, 1.2}, Case{KernelType::cubic_spline, 2.0},
                 Case{KernelType::cubic_spline, 1.5}, Case{KernelType::wendland_c2, 1.5},
                 Case{KernelType::wendland_c2, 2.0}}) {
    const Kernel k = make_kernel(c.type, 2, c.h_factor * dx);
    INFO("kernel " << static_cast<int>(c.type) << " h/dx " << c.h_factor);
    const LatticeSums s = lattice_sums(k, dx, 0.0, 0.0);
    CHECK(s.unity == Approx(1.0).epsilon(0.01));
    // ∇x = 1, ∂x/∂y = 0, ∇y = 1 from the gradient approximation (eq. 4.13).
    CHECK(s.dxdx == Approx(1.0).epsilon(0.01));
    CHECK(std::abs(s.dxdy) < 0.01);
    CHECK(s.dydy == Approx(1.0).epsilon(0.01));
    // Between the particles the interpolation still sums to one.
    const LatticeSums off = lattice_sums(k, dx, 0.31 * dx, 0.17 * dx);
    CHECK(off.unity == Approx(1.0).epsilon(0.01));
  }
}

TEST_CASE("the vector kernel loop matches the scalar kernel", "[sph][kernel]") {
  for (KernelType type : {KernelType::cubic_spline, KernelType::wendland_c2}) {
    for (int dim : {1, 2}) {
      const Kernel k = make_kernel(type, dim, 0.003);
      // Distances across both pieces of the cubic spline, the seam at R = 1 and r = 0.
      std::vector<double> dx, dy;
      for (int m = 0; m <= 40; ++m) {
        const double r = 0.999 * k.support() * m / 40.0, angle = 0.37 * m;
        dx.push_back(r * std::cos(angle));
        dy.push_back(r * std::sin(angle));
      }
      dx.push_back(k.h);
      dy.push_back(0.0);
      std::vector<double> w(dx.size()), gx = dx, gy = dy;
      for (std::size_t m = 0; m < dx.size(); ++m)
        w[m] = dx[m] * dx[m] + dy[m] * dy[m];
      kernel_terms(k, w.size(), w.data(), gx.data(), gy.data());
      for (std::size_t m = 0; m < dx.size(); ++m) {
        const double r = std::hypot(dx[m], dy[m]);
        const double scale = kernel_value(k, 0.0);
        CHECK(std::isfinite(gx[m]));
        CHECK(std::abs(w[m] - kernel_value(k, r)) <= 1e-12 * scale);
        if (r > 0.0) {
          const double f = kernel_derivative(k, r) / r;
          CHECK(std::abs(gx[m] - f * dx[m]) <= 1e-12 * scale / k.h);
          CHECK(std::abs(gy[m] - f * dy[m]) <= 1e-12 * scale / k.h);
        } else {
          CHECK(gx[m] == 0.0);
        }
      }
    }
  }
}

TEST_CASE("the 3-D rows' factor F gives the gradient of kernel_terms to the bit", "[sph][kernel]") {
  for (KernelType type : {KernelType::cubic_spline, KernelType::wendland_c2}) {
    const Kernel k = make_kernel(type, 3, 0.003);
    std::vector<double> dx, dy, dz;
    for (int m = 0; m <= 40; ++m) {
      const double r = 0.999 * k.support() * m / 40.0, a = 0.37 * m, b = 0.23 * m;
      dx.push_back(r * std::cos(a) * std::sin(b + 0.1));
      dy.push_back(r * std::sin(a) * std::sin(b + 0.1));
      dz.push_back(r * std::cos(b + 0.1));
    }
    dx.push_back(k.h);  // the cubic spline's seam
    dy.push_back(0.0);
    dz.push_back(0.0);
    const std::size_t n = dx.size();
    std::vector<double> w(n), gx = dx, gy = dy, gz = dz;
    for (std::size_t m = 0; m < n; ++m)
      w[m] = dx[m] * dx[m] + dy[m] * dy[m] + dz[m] * dz[m];
    std::vector<double> wf = w, f(n);
    kernel_terms(k, n, w.data(), gx.data(), gy.data(), gz.data());
    kernel_factors(k, n, wf.data(), f.data());
    for (std::size_t m = 0; m < n; ++m) {
      REQUIRE(wf[m] == w[m]);
      REQUIRE(f[m] * dx[m] == gx[m]);
      REQUIRE(f[m] * dy[m] == gy[m]);
      REQUIRE(f[m] * dz[m] == gz[m]);
      const double r = std::sqrt(dx[m] * dx[m] + dy[m] * dy[m] + dz[m] * dz[m]);
      if (r > 0.0)
        CHECK(std::abs(f[m] * r - kernel_derivative(k, r)) <=
              1e-12 * kernel_value(k, 0.0) / k.h);
    }
  }
}
