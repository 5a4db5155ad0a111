#pragma once
// Subpixel refinement by the inverse compositional Gauss-Newton algorithm
// (Baker & Matthews 2004, "Lucas-Kanade 20 years on", IJCV 56:221,
// doi 10.1023/B:VISI.0000011205.11775.fd; for DIC: Pan, Li & Tong 2013, "Fast, robust and
// accurate digital image correlation calculation without redundant computations",
// Exp. Mech. 53:1277, doi 10.1007/s11340-013-9717-6), with a first-order (default) or a
// second-order shape function.
//
// Shape function W(xi; p) = [(1 + ux) dx + uy dy + u, vx dx + (1 + vy) dy + v] with
// p = (u, ux, uy, v, vx, vy) about the facet centre. The steepest-descent images and the
// Hessian are built once per facet on the reference (gradients of its B-spline
// interpolant); each iteration interpolates the target at the warped points (bicubic
// B-spline with prefilter, bspline.h), forms the ZNSSD residual, solves the 6x6 system
// and composes W(p) <- W(p) o W(dp)^-1. It stops when |dp| < tolerance, the gradient
// terms scaled by the facet half-size, or after max_iterations.
//
// Second order (Gao, Cheng, Su, Xu, Zhang & Zhang 2015, "High-efficiency and high-accuracy
// digital image correlation for three-dimensional measurement", Opt. Lasers Eng. 65:73,
// doi 10.1016/j.optlaseng.2014.05.013): u(dx, dy) = u + ux dx + uy dy + uxx dx^2 / 2 +
// uxy dx dy + uyy dy^2 / 2, the same for v, twelve parameters. The warp is represented by
// the 6 x 6 matrix that maps (dx^2, dx dy, dy^2, dx, dy, 1) to the same monomials of the
// warped point (terms beyond second order dropped), so that the inverse compositional
// update is again a matrix product, W(p) <- W(p) W(dp)^-1; the Hessian is 12 x 12, still
// built once per facet. A first-order fit of a displacement that curves across a facet of
// w pixels misplaces its centre by about u'' w^2 / 24 (the mean of u'' dx^2 / 2 over the
// facet); the second-order fit removes that bias at the cost of more random error (six
// more parameters share the same pixels) and time (docs/performance.md).
//
// `automatic` refines at first order, then asks whether the six second-order terms
// explain significantly more of the residual than noise would: an F test of the
// Gauss-Newton reduction of the ZNSSD residual they predict, dS = g^T H^-1 g at the
// first-order solution (g the 12-parameter gradient, H the 12 x 12 Hessian), against what
// is left, F = (dS / 6) / ((S - dS) / (n - 14)). Pure noise gives F about 1; where F
// exceeds IcgnParams::curvature_f_limit the facet is refined again at second order and
// keeps that result if it converges (IcgnResult::shape_order says which).
//
// Threading: an IcgnRefiner is immutable after construction; refine() may be called
// concurrently (it allocates its own small buffers).

#include <array>
#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "grainflow/dic/bspline.h"

namespace grainflow::dic {

enum class ShapeFunction { first, second, automatic };
// "first", "second" or "auto"; throws ConfigError for anything else.
ShapeFunction shape_function_from_name(const std::string& name);
std::string shape_function_name(ShapeFunction shape);

struct IcgnParams {
  int max_iterations = 20;
  double tolerance = 1e-3;  // [px]
  ShapeFunction shape_function = ShapeFunction::first;
  // automatic: the F statistic of the second-order terms above which they are used [-]
  // (white noise alone exceeds 3.8 in one facet of a thousand, for facets of 100 px or
  // more; a bias about three times the second-order random error passes it).
  double curvature_f_limit = 4;
};

struct IcgnResult {
  std::array<double, 6> p{};  // u, du/dx, du/dy, v, dv/dx, dv/dy
  // The second-order terms d2u/dx2, d2u/dxdy, d2u/dy2, d2v/dx2, d2v/dxdy, d2v/dy2
  // [px^-1]; 0 at first order.
  std::array<double, 6> curvature{};
  int shape_order = 1;        // the shape function of p and the Hessian: 1 or 2
  double zncc = 0;            // 1 - ZNSSD / 2 at the final parameters
  int iterations = 0;
  bool converged = false;
  bool ok = false;          // false: Hessian singular, divergence, or left_image
  bool left_image = false;  // the warped facet reached past the target's pixel centres
  // For the standard uncertainty (uncertainty.h), at the converged parameters (ok only):
  // the m x m Gauss-Newton Hessian sum sd sd^T of the reference facet, row-major in the
  // first m^2 entries, m = parameters() (the order of p, then of curvature) [grey level^2
  // px^-2 times the moments of the shape parameters]; the ZNSSD residual per pixel in
  // reference grey levels, sum r^2 / (n - m - 2) [grey level^2] (the shape parameters,
  // the offset and the scale of the normalisation); and the scale |f - f_mean| /
  // |g - g_mean| that carries the target's noise into the residual [-].
  std::array<double, 144> hessian{};
  double residual_variance = 0;
  double intensity_ratio = 1;
  int parameters() const { return shape_order == 2 ? 12 : 6; }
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

  // Refines the facet of w x h pixels with top-left pixel (x0, y0) from `initial` (a
  // first-order warp; the second-order terms start at 0) with params.shape_function.
  IcgnResult refine(int x0, int y0, int width, int height,
                    const std::array<double, 6>& initial) const;

 private:
  IcgnResult refine_first(int x0, int y0, int width, int height,
                          const std::array<double, 6>& initial) const;
  // From `start`; with `f_limit` > 0 it stops after the first iteration's F test when
  // F <= f_limit (returned with ok false and converged false).
  IcgnResult refine_second(int x0, int y0, int width, int height, const IcgnResult& start,
                           double f_limit) const;

  std::unique_ptr<const IcgnReference> own_reference_;  // when built from a BsplineImage
  const IcgnReference& reference_;
  const BsplineImage& target_;
  IcgnParams params_;
};

}  // namespace grainflow::dic
