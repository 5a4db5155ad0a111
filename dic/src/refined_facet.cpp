#include "refined_facet.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace grainflow::dic {

DisplacementUncertainty refined_uncertainty(const double* hessian, int shape_order, int width,
                                            int height, double noise_reference, double noise_target,
                                            double intensity_ratio) {
  if (shape_order == 2) {
    std::array<double, 144> h;
    std::copy_n(hessian, 144, h.begin());
    return displacement_uncertainty_second_order(h, width, height, noise_reference, noise_target,
                                                 intensity_ratio);
  }
  std::array<double, 36> h;
  std::copy_n(hessian, 36, h.begin());
  return displacement_uncertainty(h, width, height, noise_reference, noise_target, intensity_ratio);
}

std::size_t noise_sample_stride(std::size_t facets) {
  return std::max<std::size_t>(1, facets / 4096);
}

IcgnParams split_halves(const IcgnParams& params) {
  IcgnParams first_order = params;
  first_order.shape_function = ShapeFunction::first;
  return first_order;
}

bool splits_at_discontinuity(double discrepancy, const DisplacementUncertainty& sigma,
                             const ValidationParams& validation) {
  return discrepancy >
         std::max(validation.split_limit, validation.split_sigmas * std::hypot(sigma.u, sigma.v));
}

double split_discrepancy(const IcgnRefiner& halves, int x0, int y0, int w, int h,
                         const IcgnResult& full) {
  const double cx = x0 + 0.5 * (w - 1), cy = y0 + 0.5 * (h - 1);
  const auto& p = full.p;
  const auto& c = full.curvature;
  // The facet's centre value as a first-order fit would give it (its curvature's bias).
  const double mu = p[0] + (c[0] * w * w + c[2] * h * h) / 24.0;
  const double mv = p[3] + (c[3] * w * w + c[5] * h * h) / 24.0;
  struct Half {
    int x0, y0, w, h;
  };
  const Half splits[2][2] = {{{x0, y0, w / 2, h}, {x0 + w / 2, y0, w - w / 2, h}},
                             {{x0, y0, w, h / 2}, {x0, y0 + h / 2, w, h - h / 2}}};
  double worst = 0;
  for (const auto& pair : splits) {
    IcgnResult r[2];
    double dx[2], dy[2];
    for (int k = 0; k < 2; ++k) {
      const Half& half = pair[k];
      dx[k] = half.x0 + 0.5 * (half.w - 1) - cx;
      dy[k] = half.y0 + 0.5 * (half.h - 1) - cy;
      const double u = mu + p[1] * dx[k] + p[2] * dy[k];
      const double v = mv + p[4] * dx[k] + p[5] * dy[k];
      r[k] = halves.refine(half.x0, half.y0, half.w, half.h, {u, p[1], p[2], v, p[4], p[5]});
    }
    // A half carried past the image's edge cannot be matched: that split tells nothing.
    if (r[0].left_image || r[1].left_image)
      continue;
    if (!r[0].ok || !r[0].converged || !r[1].ok || !r[1].converged)
      return std::numeric_limits<double>::infinity();
    const double ddx = dx[1] - dx[0], ddy = dy[1] - dy[0];
    const double ex = 0.25 * pair[0].w, ey = 0.25 * pair[0].h;
    const double centre =
        std::hypot(0.5 * (r[0].p[0] + r[1].p[0]) - mu, 0.5 * (r[0].p[3] + r[1].p[3]) - mv);
    const double line = std::hypot(r[1].p[0] - r[0].p[0] - p[1] * ddx - p[2] * ddy,
                                   r[1].p[3] - r[0].p[3] - p[4] * ddx - p[5] * ddy);
    double slope = 0;
    for (int j : {1, 2, 4, 5}) {
      const double extent = j == 1 || j == 4 ? ex : ey;
      slope = std::max(slope, std::abs(0.5 * (r[0].p[j] + r[1].p[j]) - p[j]) * extent);
    }
    worst = std::max({worst, centre, line, slope});
  }
  return worst;
}

}  // namespace grainflow::dic
