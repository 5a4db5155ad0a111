#pragma once
// Validation of a correlated field: a correlation threshold, a peak-ratio limit and the
// normalised median test (Westerweel & Scarano 2005, "Universal outlier detection for PIV
// data", Exp. Fluids 39:1096, doi 10.1007/s00348-005-0016-6), with optional replacement
// of outliers by the mean of their usable neighbours.
//
// The median test compares each vector with what its neighbours predict for its position:
// U_i + G_i (x_0 - x_i), G_i the neighbour's own displacement gradient (from IC-GN; zero
// without refinement, which is the original test). Without that first-order correction a
// smooth but steep field (a rotation, a shear band) fails the test wherever the
// neighbourhood is one-sided, at the border of the region or next to a rejected facet.
//
// Threading: pure functions on the Field passed in.

#include "grainflow/dic/field.h"

namespace grainflow::dic {

struct ValidationParams {
  double min_zncc = 0.6;        // below: low_correlation
  double min_peak_ratio = 1.0;  // below: low_correlation (1 disables the test)
  bool median_test = true;
  double median_threshold = 2.0;  // normalised residual above which a vector is an outlier
  double median_epsilon = 0.1;    // noise level of the displacement [px]
  int median_min_neighbours = 3;  // fewer usable neighbours: the vector is not tested
  bool replace_outliers = false;  // outlier -> replaced (mean of usable 3x3 neighbours)
  // The split-facet test of IC-GN facets (correlator.cpp; 0: off): a facet whose halves,
  // refined on their own, part from its warp by more than split_limit [px] and more than
  // split_sigmas of its standard uncertainties is flagged discontinuity. Fewer sigmas
  // catch more facets across a band edge in noisy images and flag more smooth ones
  // (docs/validation.md).
  double split_limit = 0;
  double split_sigmas = 6;
};

// The normalised median residual of facet (ix, iy) over its usable 8 neighbours, the u
// and v residuals combined as sqrt(ru^2 + rv^2); negative when fewer than
// `min_neighbours` neighbours are usable.
double normalised_median_residual(const Field& field, int ix, int iy, double epsilon,
                                  int min_neighbours);

// Applies the thresholds to facets that are still valid, then the median test (all
// residuals computed before any flag is set), then the replacement. Only statuses
// change, and the displacement of replaced facets.
void validate(Field& field, const ValidationParams& params);

// Replaces each outlier by the mean of its usable 3x3 neighbours (displacement and
// gradients) and flags it `replaced`; an outlier without usable neighbours stays.
void replace_outliers(Field& field);

}  // namespace grainflow::dic
