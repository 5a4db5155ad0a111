#include "grainflow/dic/strain.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace grainflow::dic {

GradientField fit_gradient(int nx, int ny, const std::vector<double>& x,
                           const std::vector<double>& y, const std::vector<double>& vx,
                           const std::vector<double>& vy, const std::vector<std::uint8_t>& usable,
                           const StrainParams& params) {
  const std::size_t n = static_cast<std::size_t>(nx) * ny;
  GradientField out;
  out.dudx.assign(n, 0.0);
  out.dudy.assign(n, 0.0);
  out.dvdx.assign(n, 0.0);
  out.dvdy.assign(n, 0.0);
  out.defined.assign(n, 0);
  const int m = std::max(1, params.half_window);
  for (int iy = 0; iy < ny; ++iy) {
    for (int ix = 0; ix < nx; ++ix) {
      const std::size_t i = static_cast<std::size_t>(iy) * nx + ix;
      if (!usable[i])
        continue;
      // Normal equations of the plane a + b dx + c dy, with the offsets from the centre
      // point scaled by the block's extent so the conditioning test is unit-free.
      double extent = 0;
      for (int jy = std::max(0, iy - m); jy <= std::min(ny - 1, iy + m); ++jy) {
        for (int jx = std::max(0, ix - m); jx <= std::min(nx - 1, ix + m); ++jx) {
          const std::size_t j = static_cast<std::size_t>(jy) * nx + jx;
          extent = std::max({extent, std::abs(x[j] - x[i]), std::abs(y[j] - y[i])});
        }
      }
      if (!(extent > 0))
        continue;
      Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
      Eigen::Vector3d atu = Eigen::Vector3d::Zero(), atv = Eigen::Vector3d::Zero();
      int count = 0;
      for (int jy = std::max(0, iy - m); jy <= std::min(ny - 1, iy + m); ++jy) {
        for (int jx = std::max(0, ix - m); jx <= std::min(nx - 1, ix + m); ++jx) {
          const std::size_t j = static_cast<std::size_t>(jy) * nx + jx;
          if (!usable[j])
            continue;
          const Eigen::Vector3d row(1.0, (x[j] - x[i]) / extent, (y[j] - y[i]) / extent);
          ata += row * row.transpose();
          atu += row * vx[j];
          atv += row * vy[j];
          ++count;
        }
      }
      if (count < std::max(3, params.min_points))
        continue;
      const Eigen::LDLT<Eigen::Matrix3d> solver(ata);
      // Collinear points leave a singular system: no gradient across the line.
      if (solver.info() != Eigen::Success || solver.vectorD().minCoeff() <= 1e-9 * count)
        continue;
      const Eigen::Vector3d gu = solver.solve(atu) / extent, gv = solver.solve(atv) / extent;
      out.dudx[i] = gu(1);
      out.dudy[i] = gu(2);
      out.dvdx[i] = gv(1);
      out.dvdy[i] = gv(2);
      out.defined[i] = 1;
    }
  }
  return out;
}

StrainField fit_strain(int nx, int ny, const std::vector<double>& x, const std::vector<double>& y,
                       const std::vector<double>& vx, const std::vector<double>& vy,
                       const std::vector<std::uint8_t>& usable, const StrainParams& params) {
  GradientField g = fit_gradient(nx, ny, x, y, vx, vy, usable, params);
  const std::size_t n = g.defined.size();
  StrainField out;
  out.exx = std::move(g.dudx);
  out.eyy = std::move(g.dvdy);
  out.exy.resize(n);
  out.vorticity.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    out.exy[i] = 0.5 * (g.dudy[i] + g.dvdx[i]);
    out.vorticity[i] = g.dvdx[i] - g.dudy[i];
  }
  out.defined = std::move(g.defined);
  return out;
}

}  // namespace grainflow::dic
