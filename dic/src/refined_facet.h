#pragma once
// What the Eulerian pair correlator (correlator.cpp) and the Lagrangian tracker
// (lagrangian.cpp) both do with a facet once IC-GN has converged on it: its standard
// uncertainty (uncertainty.h) and the split-facet test for a discontinuity inside it.
//
// Threading: pure functions (split_discrepancy only reads its refiner).

#include <cstddef>

#include "grainflow/dic/icgn.h"
#include "grainflow/dic/uncertainty.h"
#include "grainflow/dic/validation.h"

namespace grainflow::dic {

// The standard uncertainty of a converged facet of w x h pixels from its Hessian (the
// leading 36 entries of `hessian` at first order, 144 at second, IcgnResult::hessian's
// layout), the two images' noise [grey levels] and its intensity ratio.
DisplacementUncertainty refined_uncertainty(const double* hessian, int shape_order, int width,
                                            int height, double noise_reference, double noise_target,
                                            double intensity_ratio);

// The residual noise estimate is a median: every n-th converged facet, at most about 4096
// of them, pins it down to a percent and keeps its cost out of dense grids.
std::size_t noise_sample_stride(std::size_t facets);

// The split-facet test's halves are always refined at first order (split_discrepancy).
IcgnParams split_halves(const IcgnParams& params);

// The split-facet test (after Poissant & Barthelat 2010, "A novel 'subset splitting'
// procedure for digital image correlation on discontinuous displacement fields",
// Exp. Mech. 50:353): the facet of w x h pixels at (x0, y0), refined to `full`, is cut into
// its left and right and its top and bottom halves, each refined on its own at first
// order (`halves`) from the facet's warp. Where the displacement is at most quadratic
// across the facet, a first-order fit of a half of width w/2 centred at -w/4 gives
//   m_L = a - b w/4 + u'' w^2/24,   s_L = b - u'' w/4   (and m_R, s_R with + signs)
// against the facet's m = a + u'' w^2/24 and s = b (a, b, u'' the field's value, slope and
// curvature at the centre; a second-order facet's m is its first-order equivalent), so
//   (m_L + m_R)/2 = m,   m_R - m_L = s w/2,   (s_L + s_R)/2 = s
// hold whatever the curvature. A discontinuity inside the facet breaks them. Returned is
// the largest violation in px (the slopes' times the half's half-extent), infinite where
// a half does not converge; a split whose half left the image is not tested.
double split_discrepancy(const IcgnRefiner& halves, int x0, int y0, int w, int h,
                         const IcgnResult& full);

// The verdict on a facet's split discrepancy: a discontinuity where it exceeds both
// split_limit and split_sigmas of the facet's uncertainty. The halves' disagreement is
// noise up to a few of the facet's uncertainties (each half has half the pixels).
bool splits_at_discontinuity(double discrepancy, const DisplacementUncertainty& sigma,
                             const ValidationParams& validation);

}  // namespace grainflow::dic
