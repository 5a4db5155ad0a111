#pragma once
// Subpixel refinement by the first-order inverse compositional Gauss-Newton algorithm
// (Baker & Matthews 2004, "Lucas-Kanade 20 years on", IJCV 56:221,
// doi 10.1023/B:VISI.0000011205.11775.fd; for DIC: Pan, Li & Tong 2013, "Fast, robust and
// accurate digital image correlation calculation without redundant computations",
// Exp. Mech. 53:1277, doi 10.1007/s11340-013-9717-6).
//
// Shape function W(xi; p) = [(1 + ux) dx + uy dy + u, vx dx + (1 + vy) dy + v] with
// p = (u, ux, uy, v, vx, vy) about the facet centre. The steepest-descent images and the
// Hessian are built once per facet on the reference (gradients of its B-spline
// interpolant); each iteration interpolates the target at the warped points (bicubic
// B-spline with prefilter, bspline.h), forms the ZNSSD residual, solves the 6x6 system
// and composes W(p) <- W(p) o W(dp)^-1. It stops when |dp| < tolerance, the gradient
// terms scaled by the facet half-size, or after max_iterations.
//
// Threading: an IcgnRefiner is immutable after construction; refine() may be called
// concurrently (it allocates its own small buffers).

#include <array>
#include <memory>

#include <opencv2/core.hpp>

#include "grainflow/dic/bspline.h"

namespace grainflow::dic {

struct IcgnParams {
  int max_iterations = 20;
  double tolerance = 1e-3;  // [px]
};

struct IcgnResult {
  std::array<double, 6> p{};  // u, du/dx, du/dy, v, dv/dx, dv/dy
  double zncc = 0;            // 1 - ZNSSD / 2 at the final parameters
  int iterations = 0;
  bool converged = false;
  bool ok = false;          // false: Hessian singular, divergence, or left_image
  bool left_image = false;  // the warped facet reached past the target's pixel centres
  // For the standard uncertainty (uncertainty.h), at the converged parameters (ok only):
  // the 6 x 6 Gauss-Newton Hessian sum sd sd^T of the reference facet, row-major
  // [grey level^2 px^-2 times the moments of the shape parameters]; the ZNSSD residual
  // per pixel in reference grey levels, sum r^2 / (n - 8) [grey level^2] (six shape
  // parameters, the offset and the scale of the normalisation); and the scale
  // |f - f_mean| / |g - g_mean| that carries the target's noise into the residual [-].
  std::array<double, 36> hessian{};
  double residual_variance = 0;
  double intensity_ratio = 1;
};

// The reference side of IC-GN: the interpolant's values and exact gradients at every pixel
// centre of a reference image. Computed once per reference image; a tracker whose
// reference stays for many stages keeps it and builds a cheap refiner per target.
struct IcgnReference {
  explicit IcgnReference(const BsplineImage& reference);
  int width = 0, height = 0;
  cv::Mat values, grad_x, grad_y;  // CV_32F
};

class IcgnRefiner {
 public:
  // `reference` and `target` must outlive the refiner. Gradients of the reference
  // interpolant are computed here (once per reference image).
  IcgnRefiner(const BsplineImage& reference, const BsplineImage& target, const IcgnParams& params);
  // With the reference gradients computed beforehand; `reference` must outlive the refiner.
  IcgnRefiner(const IcgnReference& reference, const BsplineImage& target, const IcgnParams& params);

  // Refines the facet of w x h pixels with top-left pixel (x0, y0) from `initial`.
  IcgnResult refine(int x0, int y0, int width, int height,
                    const std::array<double, 6>& initial) const;

 private:
  std::unique_ptr<const IcgnReference> own_reference_;  // when built from a BsplineImage
  const IcgnReference& reference_;
  const BsplineImage& target_;
  IcgnParams params_;
};

}  // namespace grainflow::dic
