#pragma once
// Standard uncertainty of a facet's displacement from the converged IC-GN Hessian and the
// image noise (Wang, Sutton, Bao, Ke & Schreier 2009, "Quantitative error assessment in
// pattern matching: effects of intensity pattern noise, interpolation, strain and image
// contrast on motion measurements", Strain 45:160, doi 10.1111/j.1475-1305.2008.00592.x;
// the ZNSSD-ZNCC relation sum r^2 = 2 |f|^2 (1 - ZNCC) from Pan, Xie & Wang 2010,
// "Equivalence of digital image correlation criteria for pattern matching", Appl. Opt.
// 49:5501).
//
// Derivation. IC-GN minimises sum_k r_k^2 with the ZNSSD residual written in the
// reference's grey levels, r_k = f_k - (|f|/|g|) (g_k - g_mean) (icgn.cpp): the criterion
// |f/|f| - g/|g||^2 times |f|^2, so the residual and the noise are normalised alike and the
// factor |f|^2 cancels between the Hessian and the noise. Write f = f0 + n_f and
// g = g0 + n_g with white noise of variances s_f^2, s_g^2, ratio = |f - f_mean| /
// |g - g_mean|, sd_k the steepest-descent images of the (noisy) reference and
// H = sum_k sd_k sd_k^T the Hessian IC-GN solves with. At convergence sum_k sd_k r_k = 0;
// linearised about the true parameters, r_k = n_f,k - ratio n_g,k - J0_k . dp with J0 the
// noise-free pattern's steepest-descent images, so
//     dp = A^-1 sum_k sd_k (n_f,k - ratio n_g,k),   A = sum_k sd_k J0_k^T.
// Without noise in the reference, A = H and cov(p) = ratio^2 s_g^2 H^-1; with equal noise
// s in both images the pattern part alone gives 2 s^2 H^-1, the factor 2 of Wang et al.
// for independent noise in both images. The reference's noise also enters its gradients:
// sd = J0 + J_n with E sum J_n J_n^T = c s_f^2 D, c the variance of the spline gradient
// of unit white noise (spline_gradient_noise_variance: 1.39 px^-2 for the cubic B-spline
// at pixel centres) and D = diag(n, sum dx^2, sum dy^2) for each gradient component
// (second order: the sums of the products of the monomials, not diagonal). So
//     A ~ H - c s_f^2 D,
//     cov(p) = A^-1 [(s_f^2 + ratio^2 s_g^2) A + ratio^2 s_g^2 c s_f^2 D] A^-1:
// the noise gradients meet the target's noise, but not the reference's own (the spline
// gradient at a pixel is an antisymmetric combination of its neighbours, so
// sum_k grad n_f,k n_f,k cancels in pairs). The plain 2 s^2 H^-1 underestimates sigma by
// 10-15 % at 3 % noise on the test patterns (c s^2 is a fifth of <|grad f|^2> there),
// hence the full form. The standard uncertainty of u is the sqrt of the (u, u) entry of
// cov(p) with the full 6 x 6 (or 12 x 12) matrices, not the inverse of the 2 x 2 translational
// block: the gradient parameters are estimated together with u and share its error. Systematic
// errors are not in sigma: interpolation bias (below 0.002 px here, docs/validation.md), and the
// first-order shape function's mismatch in curved fields (which the second-order one removes,
// icgn.h).
//
// The noise s (one standard deviation per image, in grey levels) is, in this order:
//  - the user's value (`correlation.noise_level`), the same for both images;
//  - estimated per image pair, by default from the residuals of the converged facets:
//    E sum r^2 / (n - 8) = s_f^2 + ratio^2 s_g^2 a, where a (target_noise_attenuation) is
//    the variance of the spline interpolant of unit white noise at the warped points'
//    subpixel positions (1 at whole pixels, 0.57 at half a pixel in x and y: the
//    interpolant smooths the noise between samples, though not the pattern, whose
//    gradients lie well below the spline's roll-off, so the error sees the full s_g^2).
//    The pair's s^2 is the median of residual_variance_i / (1 + ratio_i^2 a_i) over the
//    converged facets (every n-th of them in grids of more than 4096 facets) (robust against a
//    facet whose residual is raised by a misfit, such as one that straddles a shear band);
//  - or, on request, from each image alone by Immerkaer's Laplacian-difference estimator
//    (Immerkaer 1996, "Fast noise variance estimation", CVIU 64:300,
//    doi 10.1006/cviu.1996.0060), which counts any fine texture of the pattern as noise and
//    so overestimates s on speckle images (docs/validation.md gives the figures).
//
// The k x k integration matrix averages m facets whose windows overlap when the step is
// below the facet size. Their errors are then correlated; the model used is that the
// correlation of two facets' errors is the share of their pixels they hold in common,
// (1 - |dx|/w)(1 - |dy|/h) for centres dx, dy apart (each error is a sum over its own
// pixels of the gradient times the noise; the shared pixels carry the same noise). Then
//     sigma_mean^2 = (1/m^2) sum_i sum_j rho_ij sigma_i sigma_j,
// which is sigma/k for facets that do not overlap and sigma for facets that coincide.
// docs/validation.md gives the measured scatter of averaged facets against it.
//
// Threading: pure functions.

#include <array>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "grainflow/dic/field.h"

namespace grainflow::dic {

enum class NoiseEstimator { residual, image };
NoiseEstimator noise_estimator_from_name(const std::string& name);  // throws ConfigError
std::string noise_estimator_name(NoiseEstimator estimator);

struct UncertaintyParams {
  NoiseEstimator estimator = NoiseEstimator::residual;
  // The noise standard deviation of every image [grey levels]; negative: estimate it.
  double noise_level = -1;
};

// Immerkaer's estimate of the standard deviation of white Gaussian noise of a grey image
// (CV_32F): sqrt(pi / 2) / (6 (W - 2)(H - 2)) sum |I * N| over the interior, with the mask
// N = [1 -2 1; -2 4 -2; 1 -2 1] (the difference of two Laplacians, blind to planes and to
// most smooth structure). 0 for an image smaller than 3 x 3.
double image_noise_level(const cv::Mat& image);

// The variance of the cubic B-spline interpolant (bspline.h) of unit white noise at
// offset t from a sample in one axis (t in [0, 1]; 1 at 0 and 1, 0.76 at 0.5).
double spline_noise_variance(double t);
// The variance of that interpolant's derivative at a sample of unit white noise [px^-2].
double spline_gradient_noise_variance();

// The mean over a facet of w x h pixels centred at (centre_x, centre_y) of the variance
// of the interpolated unit noise at its points warped by p (icgn.h order): the product
// of spline_noise_variance of the subpixel parts in x and y, sampled on 4 x 4 points.
double target_noise_attenuation(const std::array<double, 6>& p, double centre_x,
                                double centre_y, int width, int height);

// The pair's noise level [grey levels] from the residuals of its converged facets:
// sqrt(median over i with use[i] of residual_variance[i] / (1 + ratio[i]^2 a[i])), a the
// target_noise_attenuation of each facet; NaN when no facet is used.
double residual_noise_level(const std::vector<double>& residual_variance,
                            const std::vector<double>& intensity_ratio,
                            const std::vector<double>& attenuation,
                            const std::vector<unsigned char>& use);

// The standard uncertainties [px] of u and v of a facet of w x h pixels from its IC-GN
// Hessian (IcgnResult::hessian), the noise of the two images [grey levels] and its
// intensity ratio |f|/|g| (IcgnResult::intensity_ratio): the (u, u) and (v, v) entries
// of cov(p) as derived above, with A = H - c s_f^2 D (A = H where that is not positive
// definite). NaN for a singular Hessian.
struct DisplacementUncertainty {
  double u = 0, v = 0;
};
DisplacementUncertainty displacement_uncertainty(const std::array<double, 36>& hessian, int width,
                                                 int height, double noise_reference,
                                                 double noise_target, double intensity_ratio);
// The same for the second-order shape function's 12 x 12 Hessian (IcgnResult::hessian of
// shape_order 2): D then holds the moments of the monomials 1, dx, dy, dx^2/2, dx dy,
// dy^2/2 of each gradient component, off-diagonal terms included.
DisplacementUncertainty displacement_uncertainty_second_order(
    const std::array<double, 144>& hessian, int width, int height, double noise_reference,
    double noise_target, double intensity_ratio);

// The uncertainty of the k x k integration matrix's mean (integration_matrix.h) under the
// overlap-correlation model above, in place: `sigma` one value per facet, the facets of
// `field` that are usable contributing, the facet windows facet_width x facet_height px at
// the field's spacing. A contributing facet whose sigma is not finite (a replaced outlier)
// is counted with the largest sigma of the block. k = 1 leaves `sigma` unchanged.
void apply_integration_matrix_uncertainty(std::vector<double>& sigma, const Field& field, int k,
                                          int facet_width, int facet_height);

// The standard uncertainty of a tracked facet's velocity (lagrangian.h): the chord from its
// position at the previous stage to this one over their time apart, `to_velocity` =
// length unit per px / |dt|. `sigma_now`, `sigma_before`: the standard uncertainties of
// the two positions' displacements since their reference stage [px]. Where both were
// measured against the same reference image (`same_reference`) their errors are taken as
// independent, to_velocity * sqrt(sigma_now^2 + sigma_before^2), which errs high: they
// share that image's noise. Where this stage was matched on a reference moved to the
// previous stage, that position is the reference itself: to_velocity * sigma_now.
// docs/formats.md, "Lagrangian results".
double tracked_velocity_uncertainty(double sigma_now, double sigma_before, bool same_reference,
                                    double to_velocity);

}  // namespace grainflow::dic
