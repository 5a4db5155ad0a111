#pragma once
// Integer-pixel facet matching by zero-normalised cross-correlation (ZNCC) computed with
// FFTs in single precision (FFTW), then a subpixel peak fit (subpixel.h).
//
// For a facet f of w x h pixels and a target window g of W x H pixels (w + 2m and h + 2m,
// m = search margin, rounded up to FFT-friendly sizes) the cross-correlation of the
// zero-mean facet with the window is computed at every lag in the window: along x as a
// product of 1-D FFTs of the rows (the facet rows zero-padded to W, so no lag wraps),
// along y as a plain sum over the facet rows for each vertical lag, then one inverse
// 1-D FFT per vertical lag. Facets in one column of the grid share their rows, so each
// image row is transformed once per column rather than once per facet, and two real rows
// travel in one complex transform. The correlation is exact at every lag (no wrap-around,
// no windowing). It is normalised with the facet norm and the window's local sums of g
// and g^2 under the facet footprint from summed-area tables (Lewis 1995, "Fast
// normalized cross-correlation", Vision Interface, pp. 120-123), so the surface is a true
// correlation coefficient in [-1, 1] at every lag.
// A facet of zero variance is flagged no_texture; a window position of zero variance
// scores 0. Near the image border the window is shifted to stay inside the image, so the
// search range there is asymmetric but every tested lag is exact.
//
// Threading: correlate() parallelises over columns of facets with OpenMP; each thread owns
// one workspace (FFT buffers and row spectra) for the call, and the results do not depend
// on the number of threads. FFTW plans are made once per
// window width for the whole process and shared; the FFTW planner is serialised by a
// process-wide mutex, executing a plan is thread-safe. An FftCorrelator is immutable
// after construction and correlate() may be called from several threads.
//
// Plans are measured (FFTW_MEASURE): FFTW times candidate algorithms and keeps the
// fastest, so two processes may pick different plans for one size, and results then
// differ in the last bits. What FFTW measured (its "wisdom") can be exported as text and
// imported into another process before it plans: plans made after the import are the
// exporting process's, and results repeat bit for bit.

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "grainflow/dic/field.h"
#include "grainflow/dic/subpixel.h"

namespace grainflow::dic {

struct CorrelatorParams {
  int facet_width = 32, facet_height = 32;  // [px]
  int search_margin = 16;  // lags tested at least either side [px] (the window is rounded up
                           // to an FFT-friendly size, which may widen the search a little)
  SubpixelMethod subpixel = SubpixelMethod::gaussian;
};

struct PeakResult {
  double u = 0, v = 0;          // displacement of the facet centre [px], integer + subpixel
  float zncc = 0;               // correlation at the integer peak [-]
  float peak_ratio = 0;         // highest / second-highest local maximum (inf if none > 0)
  bool at_search_edge = false;  // the peak lies on the border of the tested lags
  FacetStatus status = FacetStatus::valid;  // valid, masked or no_texture
};

// The window size along one axis for a facet size and search margin: facet + 2 margin
// rounded up to a size with prime factors 2, 3, 5, 7 only (FFTW is slow on large primes).
int search_window_size(int facet, int margin);

// The no-texture rule: grey levels of this variance about this mean are constant up to
// rounding (the facet or window carries nothing to correlate).
bool negligible_variance(double variance, double mean);

// FFTW's wisdom of this process (every plan measured so far) as text.
std::string export_fft_wisdom();
// Adds exported wisdom; plans made afterwards for its sizes are the ones it records.
// False when FFTW rejects the text (not wisdom, or from another FFTW build).
bool import_fft_wisdom(const std::string& wisdom);
// The same through a file: importing a missing file does nothing, one FFTW rejects is an
// InputError naming it; exporting writes every plan measured so far (atomically).
void import_fft_wisdom_file(const std::filesystem::path& path);
void export_fft_wisdom_file(const std::filesystem::path& path);

class FftCorrelator {
 public:
  // Throws ConfigError if a size is not positive or the margin is negative.
  explicit FftCorrelator(const CorrelatorParams& params);
  ~FftCorrelator();
  FftCorrelator(const FftCorrelator&) = delete;
  FftCorrelator& operator=(const FftCorrelator&) = delete;

  // Correlates the facets centred at `centres` (facet size of this correlator) between
  // `reference` and `target` (CV_32F, same size). `active[i] == 0` marks a facet masked.
  // `predictor` (optional, px) shifts each search window; its value is rounded.
  // A facet reaching past the image border is moved inside it (coarse passes).
  // The window must fit the image: throws ConfigError otherwise.
  std::vector<PeakResult> correlate(const cv::Mat& reference, const cv::Mat& target,
                                    const std::vector<cv::Point2d>& centres,
                                    const std::vector<unsigned char>& active,
                                    const std::vector<cv::Point2d>* predictor = nullptr) const;

  const CorrelatorParams& params() const { return params_; }

 private:
  struct Plans;  // FFTW plans of one window width, shared by the process
  CorrelatorParams params_;
  int window_width_ = 0, window_height_ = 0;
  std::shared_ptr<const Plans> plans_;
};

}  // namespace grainflow::dic
