#pragma once
// Velocity gradients by a local least-squares plane fit (Pan, Asundi, Xie & Gao 2009,
// "Digital image correlation using iterative least squares and pointwise least squares for
// displacement field and strain field measurements", Optics and Lasers in Engineering
// 47:865, doi 10.1016/j.optlaseng.2008.10.014): for each usable grid point, vx and vy
// are fitted by planes a + b x + c y over the usable points of the (2m+1) x (2m+1) block
// of grid points centred on it; the slopes are the gradients. From them the strain-rate
// components exx = dvx/dx, eyy = dvy/dy, exy = (dvx/dy + dvy/dx)/2 and the vorticity
// w = dvy/dx - dvx/dy.
//
// Threading: pure function.

#include <cstdint>
#include <vector>

namespace grainflow::dic {

struct StrainParams {
  int half_window = 1;  // m: the plane is fitted over (2m+1)^2 grid points
  int min_points = 4;   // fewer usable points (or collinear): no gradient there
};

struct StrainField {
  std::vector<double> exx, eyy, exy, vorticity;  // [1/s] (units of the inputs / length)
  std::vector<std::uint8_t> defined;             // 1 where the fit was possible
};

struct GradientField {
  std::vector<double> dudx, dudy, dvdx, dvdy;  // slopes of the two fitted planes
  std::vector<std::uint8_t> defined;           // 1 where the fit was possible
};

// The plane fit itself: the gradients of the fields `u`, `v` over the coordinates `x`,
// `y` (for a tracked facet field: the current positions over the reference positions
// give the deformation gradient). All nx * ny, row-major.
GradientField fit_gradient(int nx, int ny, const std::vector<double>& x,
                           const std::vector<double>& y, const std::vector<double>& u,
                           const std::vector<double>& v, const std::vector<std::uint8_t>& usable,
                           const StrainParams& params);

// `x`, `y`: grid point coordinates; `vx`, `vy`: the field; `usable`: non-zero where the
// point may be used. All nx * ny, row-major.
StrainField fit_strain(int nx, int ny, const std::vector<double>& x, const std::vector<double>& y,
                       const std::vector<double>& vx, const std::vector<double>& vy,
                       const std::vector<std::uint8_t>& usable, const StrainParams& params);

}  // namespace grainflow::dic
