#pragma once
// One image pair through the whole facet pipeline: coarse-to-fine FFT-CC passes (larger
// facets first; each pass's validated field predicts the search window of the next),
// the final FFT-CC pass with the subpixel fit, optional IC-GN refinement, validation and
// the integration matrix. See fft_correlator.h, icgn.h, validation.h and
// integration_matrix.h for the algorithms and their references.
//
// Threading: a PairCorrelator is immutable after construction; correlate() runs its
// facet loops with OpenMP and may itself be called from several threads.

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "grainflow/dic/bspline.h"
#include "grainflow/dic/facet_grid.h"
#include "grainflow/dic/fft_correlator.h"
#include "grainflow/dic/field.h"
#include "grainflow/dic/icgn.h"
#include "grainflow/dic/subpixel.h"
#include "grainflow/dic/uncertainty.h"
#include "grainflow/dic/validation.h"

namespace grainflow::dic {

// Threads of the facet loops of every correlator in the process (0: all cores). Call
// before correlating, from the main thread.
void set_facet_threads(int threads);

enum class Refinement { none, icgn };
Refinement refinement_from_name(const std::string& name);  // throws ConfigError
std::string refinement_name(Refinement refinement);

struct CorrelationParams {
  int search_margin = 16;          // search margin of the first pass [px]
  std::vector<int> coarse_facets;  // square facet sizes of the coarse passes, largest first
  int pass_margin = 4;             // search margin of every pass after the first [px]
  SubpixelMethod subpixel = SubpixelMethod::gaussian;
  Refinement refinement = Refinement::icgn;
  IcgnParams icgn;
  ValidationParams validation;
  UncertaintyParams uncertainty;  // sigma_u, sigma_v of IC-GN facets (uncertainty.h)
  int integration_k = 1;          // odd; 1 = none
};

class PairCorrelator {
 public:
  // Throws ConfigError for inconsistent parameters (even integration_k, a coarse facet
  // not larger than the facet, negative margins, a noise level that is NaN).
  PairCorrelator(const FacetGrid& grid, const CorrelationParams& params);
  ~PairCorrelator();

  // `reference`, `target`: CV_32F of the grid's image size. The B-spline images are made
  // here when IC-GN needs them and none are given (callers that reuse a frame pass them).
  Field correlate(const cv::Mat& reference, const cv::Mat& target,
                  const BsplineImage* reference_spline = nullptr,
                  const BsplineImage* target_spline = nullptr) const;

  const FacetGrid& grid() const { return grid_; }
  const CorrelationParams& params() const { return params_; }

 private:
  const FacetGrid& grid_;
  CorrelationParams params_;
  std::vector<cv::Point2d> centres_;
  std::vector<unsigned char> active_;
  std::vector<std::unique_ptr<FftCorrelator>> passes_;  // coarse ones, then the final one
};

}  // namespace grainflow::dic
