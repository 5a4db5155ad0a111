#include "grainflow/dic/correlator.h"

#include <algorithm>
#include <cmath>
#include <limits>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "grainflow/common/error.h"
#include "grainflow/dic/integration_matrix.h"
#include "refined_facet.h"

namespace grainflow::dic {

void set_facet_threads(int threads) {
#ifdef _OPENMP
  omp_set_num_threads(threads > 0 ? threads : omp_get_num_procs());
#else
  (void)threads;
#endif
}

Refinement refinement_from_name(const std::string& name) {
  if (name == "none")
    return Refinement::none;
  if (name == "icgn")
    return Refinement::icgn;
  throw ConfigError("unknown refinement '" + name + "' (choose none or icgn)");
}

std::string refinement_name(Refinement refinement) {
  return refinement == Refinement::icgn ? "icgn" : "none";
}

PairCorrelator::PairCorrelator(const FacetGrid& grid, const CorrelationParams& params)
    : grid_(grid), params_(params) {
  if (params.integration_k <= 0 || params.integration_k % 2 == 0) {
    throw ConfigError("integration matrix size " + std::to_string(params.integration_k) +
                      ": must be odd and positive");
  }
  if (std::isnan(params.uncertainty.noise_level)) {
    throw ConfigError(
        "noise level is NaN: give a level in grey levels, or a negative one to "
        "estimate it");
  }
  if (params.search_margin < 1 || params.pass_margin < 1) {
    throw ConfigError("search margins must be at least 1 px");
  }
  const auto& gp = grid.params();
  int previous = 0;
  for (int size : params.coarse_facets) {
    if (size <= std::max(gp.facet_width, gp.facet_height) || (previous > 0 && size >= previous)) {
      throw ConfigError("coarse facet " + std::to_string(size) +
                        " px: coarse passes must be larger than the facet and decreasing");
    }
    previous = size;
  }
  centres_.reserve(grid.size());
  active_.reserve(grid.size());
  for (std::size_t i = 0; i < grid.size(); ++i) {
    centres_.emplace_back(grid.centre_x(i), grid.centre_y(i));
    active_.push_back(grid.active(i) ? 1 : 0);
  }
  bool first = true;
  for (int size : params.coarse_facets) {
    CorrelatorParams cp;
    cp.facet_width = cp.facet_height = size;
    cp.search_margin = first ? params.search_margin : params.pass_margin;
    cp.subpixel = params.subpixel;
    passes_.push_back(std::make_unique<FftCorrelator>(cp));
    first = false;
  }
  CorrelatorParams cp;
  cp.facet_width = gp.facet_width;
  cp.facet_height = gp.facet_height;
  cp.search_margin = first ? params.search_margin : params.pass_margin;
  cp.subpixel = params.subpixel;
  passes_.push_back(std::make_unique<FftCorrelator>(cp));
}

PairCorrelator::~PairCorrelator() = default;

namespace {

Field field_from_peaks(const FacetGrid& grid, const std::vector<PeakResult>& peaks) {
  Field field(grid.nx(), grid.ny());
  field.spacing_x = grid.params().step_x;
  field.spacing_y = grid.params().step_y;
  for (std::size_t i = 0; i < peaks.size(); ++i) {
    field.u[i] = peaks[i].u;
    field.v[i] = peaks[i].v;
    field.zncc[i] = peaks[i].zncc;
    field.peak_ratio[i] = peaks[i].peak_ratio;
    field.status[i] = peaks[i].status;
  }
  return field;
}

// A coarse pass's field as the predictor of the next: usable facets keep their value,
// the others take the mean of the usable ones (0 if there are none).
std::vector<cv::Point2d> predictor_from(const Field& field) {
  cv::Point2d mean(0, 0);
  int count = 0;
  for (std::size_t i = 0; i < field.size(); ++i) {
    if (!field.usable(i))
      continue;
    mean += cv::Point2d(field.u[i], field.v[i]);
    ++count;
  }
  if (count > 0)
    mean /= count;
  std::vector<cv::Point2d> out(field.size(), mean);
  for (std::size_t i = 0; i < field.size(); ++i) {
    if (field.usable(i))
      out[i] = cv::Point2d(field.u[i], field.v[i]);
  }
  return out;
}

}  // namespace

Field PairCorrelator::correlate(const cv::Mat& reference, const cv::Mat& target,
                                const BsplineImage* reference_spline,
                                const BsplineImage* target_spline) const {
  CV_Assert(reference.size() == grid_.image_size() && target.size() == grid_.image_size());
  std::vector<cv::Point2d> predictor;
  for (std::size_t pass = 0; pass + 1 < passes_.size(); ++pass) {
    const auto peaks = passes_[pass]->correlate(reference, target, centres_, active_,
                                                predictor.empty() ? nullptr : &predictor);
    Field coarse = field_from_peaks(grid_, peaks);
    ValidationParams vp = params_.validation;
    vp.replace_outliers = true;  // a predictor needs a value everywhere it can have one
    validate(coarse, vp);
    predictor = predictor_from(coarse);
  }
  const auto peaks = passes_.back()->correlate(reference, target, centres_, active_,
                                               predictor.empty() ? nullptr : &predictor);
  Field field = field_from_peaks(grid_, peaks);

  if (params_.refinement == Refinement::icgn) {
    std::unique_ptr<BsplineImage> own_ref, own_tgt;
    if (reference_spline == nullptr) {
      own_ref = std::make_unique<BsplineImage>(reference);
      reference_spline = own_ref.get();
    }
    if (target_spline == nullptr) {
      own_tgt = std::make_unique<BsplineImage>(target);
      target_spline = own_tgt.get();
    }
    const IcgnReference reference_gradients(*reference_spline);
    const IcgnRefiner refiner(reference_gradients, *target_spline, params_.icgn);
    const IcgnRefiner halves(reference_gradients, *target_spline, split_halves(params_.icgn));
    const int fw = grid_.params().facet_width, fh = grid_.params().facet_height;
    const auto count = static_cast<std::ptrdiff_t>(field.size());
    // What the uncertainty needs of each converged facet (uncertainty.h); the 12 x 12
    // Hessians only where a second-order shape function may be used.
    std::vector<std::array<double, 36>> hessian(field.size());
    std::vector<std::array<double, 144>> hessian_second(
        params_.icgn.shape_function == ShapeFunction::first ? 0 : field.size());
    std::vector<double> residual(field.size(), 0), ratio(field.size(), 1);
    std::vector<double> attenuation(field.size(), 1);
    const bool residual_noise = params_.uncertainty.noise_level < 0 &&
                                params_.uncertainty.estimator == NoiseEstimator::residual;
    const std::size_t noise_stride = noise_sample_stride(field.size());
    std::vector<unsigned char> noise_sample(field.size(), 0);
    std::vector<unsigned char> converged(field.size(), 0);
    const double split_limit = params_.validation.split_limit;
    std::vector<double> split(split_limit > 0 ? field.size() : 0, 0);
#pragma omp parallel for schedule(dynamic, 8)
    for (std::ptrdiff_t i = 0; i < count; ++i) {
      if (field.status[i] != FacetStatus::valid)
        continue;
      const int x0 = static_cast<int>(std::lround(centres_[i].x - 0.5 * (fw - 1)));
      const int y0 = static_cast<int>(std::lround(centres_[i].y - 0.5 * (fh - 1)));
      const IcgnResult r = refiner.refine(x0, y0, fw, fh, {field.u[i], 0, 0, field.v[i], 0, 0});
      // The order of the refinement that ran, converged or not (0 where none iterated).
      field.shape_order[i] = static_cast<std::uint8_t>(r.iterations > 0 ? r.shape_order : 0);
      if (!r.ok || !r.converged) {
        // A facet carried out of the image cannot be matched over its whole area, and one
        // that does not converge has no reliable match.
        if (r.left_image || !r.converged || peaks[i].at_search_edge) {
          field.status[i] = FacetStatus::low_correlation;
        }
        field.iterations[i] = r.iterations;
        continue;
      }
      field.u[i] = r.p[0];
      field.dudx[i] = r.p[1];
      field.dudy[i] = r.p[2];
      field.v[i] = r.p[3];
      field.dvdx[i] = r.p[4];
      field.dvdy[i] = r.p[5];
      field.zncc[i] = static_cast<float>(r.zncc);
      field.iterations[i] = r.iterations;
      if (r.shape_order == 2)
        hessian_second[i] = r.hessian;
      else
        std::copy_n(r.hessian.begin(), 36, hessian[i].begin());
      residual[i] = r.residual_variance;
      ratio[i] = r.intensity_ratio;
      converged[i] = 1;
      if (split_limit > 0)
        split[i] = split_discrepancy(halves, x0, y0, fw, fh, r);
      if (residual_noise && static_cast<std::size_t>(i) % noise_stride == 0) {
        attenuation[i] =
            target_noise_attenuation(r.p, x0 + 0.5 * (fw - 1), y0 + 0.5 * (fh - 1), fw, fh);
        noise_sample[i] = 1;
      }
    }
    // The noise of both images, then every converged facet's uncertainty. The residual
    // estimate is taken before validation on purpose: it is a median, and the facets that
    // validation rejects are few.
    double noise_reference = params_.uncertainty.noise_level;
    double noise_target = noise_reference;
    if (noise_reference < 0) {
      if (params_.uncertainty.estimator == NoiseEstimator::image) {
        noise_reference = image_noise_level(reference);
        noise_target = image_noise_level(target);
      } else {
        noise_reference = noise_target =
            residual_noise_level(residual, ratio, attenuation, noise_sample);
      }
    }
    field.noise_level = noise_reference;
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t i = 0; i < count; ++i) {
      if (!converged[i])
        continue;
      const bool second = hessian_second.size() > 0 && field.shape_order[i] == 2;
      const DisplacementUncertainty sigma =
          refined_uncertainty(second ? hessian_second[i].data() : hessian[i].data(),
                              second ? 2 : 1, fw, fh, noise_reference, noise_target, ratio[i]);
      field.sigma_u[i] = sigma.u;
      field.sigma_v[i] = sigma.v;
      if (split_limit > 0 && splits_at_discontinuity(split[i], sigma, params_.validation))
        field.status[i] = FacetStatus::discontinuity;
    }
  } else {
    // Without refinement a peak on the border of the search range may lie beyond it.
    for (std::size_t i = 0; i < field.size(); ++i) {
      if (field.status[i] == FacetStatus::valid && peaks[i].at_search_edge) {
        field.status[i] = FacetStatus::low_correlation;
      }
    }
  }
  validate(field, params_.validation);
  // Only valid facets keep an uncertainty: an outlier's, or a replaced one's, is not known.
  for (std::size_t i = 0; i < field.size(); ++i) {
    if (field.status[i] != FacetStatus::valid) {
      field.sigma_u[i] = field.sigma_v[i] = std::numeric_limits<double>::quiet_NaN();
    }
  }
  apply_integration_matrix(field, params_.integration_k);
  const auto& gp = grid_.params();
  apply_integration_matrix_uncertainty(field.sigma_u, field, params_.integration_k, gp.facet_width,
                                       gp.facet_height);
  apply_integration_matrix_uncertainty(field.sigma_v, field, params_.integration_k, gp.facet_width,
                                       gp.facet_height);
  return field;
}

}  // namespace grainflow::dic
