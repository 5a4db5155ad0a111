#include "grainflow/dic/lagrangian.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "grainflow/common/error.h"
#include "grainflow/dic/bspline.h"
#include "grainflow/dic/fft_correlator.h"
#include "grainflow/dic/icgn.h"
#include "grainflow/dic/integration_matrix.h"
#include "grainflow/dic/uncertainty.h"
#include "refined_facet.h"

namespace grainflow::dic {

TrackingParams::Scope tracking_scope_from_name(const std::string& name) {
  if (name == "facet")
    return TrackingParams::Scope::facet;
  if (name == "field")
    return TrackingParams::Scope::field;
  throw ConfigError("unknown reference update scope '" + name + "' (choose facet or field)");
}

std::string tracking_scope_name(TrackingParams::Scope scope) {
  return scope == TrackingParams::Scope::field ? "field" : "facet";
}

TrackingParams::StrainSource strain_source_from_name(const std::string& name) {
  if (name == "fit")
    return TrackingParams::StrainSource::fit;
  if (name == "icgn")
    return TrackingParams::StrainSource::icgn;
  throw ConfigError("unknown strain source '" + name + "' (choose fit or icgn)");
}

std::string strain_source_name(TrackingParams::StrainSource source) {
  return source == TrackingParams::StrainSource::icgn ? "icgn" : "fit";
}

std::size_t TrackedField::count(FacetStatus s) const {
  return static_cast<std::size_t>(std::count(status.begin(), status.end(), s));
}

std::size_t TrackedStage::count_all(FacetStatus s) const {
  std::size_t total = count(s);
  for (const TrackedField& g : generations)
    total += g.count(s);
  return total;
}

namespace {

using Mat2 = Eigen::Matrix2d;
using Mat3 = Eigen::Matrix3d;
using Vec2 = Eigen::Vector2d;
using Params6 = std::array<double, 6>;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Mat3 translation(const Vec2& t) {
  Mat3 m = Mat3::Identity();
  m(0, 2) = t.x();
  m(1, 2) = t.y();
  return m;
}

// IC-GN's parameters (about the facet centre c) as an affine map of absolute pixel
// coordinates, and back.
Mat3 absolute_warp(const Params6& p, const Vec2& c) {
  Mat3 w;
  w << 1.0 + p[1], p[2], p[0], p[4], 1.0 + p[5], p[3], 0.0, 0.0, 1.0;
  return translation(c) * w * translation(-c);
}

Params6 relative_params(const Mat3& absolute, const Vec2& c) {
  const Mat3 w = translation(-c) * absolute * translation(c);
  return {w(0, 2), w(0, 0) - 1.0, w(0, 1), w(1, 2), w(1, 0), w(1, 1) - 1.0};
}

Mat2 green_lagrange(const Mat2& f) {
  return 0.5 * (f.transpose() * f - Mat2::Identity());
}

// The distortion of a facet relative to its reference: the largest principal
// Green-Lagrange strain in magnitude.
double distortion(const Mat2& f) {
  const Eigen::SelfAdjointEigenSolver<Mat2> solver(green_lagrange(f));
  return solver.eigenvalues().cwiseAbs().maxCoeff();
}

struct Frame {
  int position = 0;
  cv::Mat image;
  BsplineImage spline;
  std::unique_ptr<IcgnReference> gradients;  // made when the frame becomes a reference
  double noise = -1;  // the image's own noise estimate [grey levels], made when asked for

  Frame(const cv::Mat& frame, int pos) : position(pos), image(frame), spline(frame) {}
  double image_noise() {
    if (noise < 0)
      noise = image_noise_level(image);
    return noise;
  }
  const IcgnReference& reference() {
    if (!gradients)
      gradients = std::make_unique<IcgnReference>(spline);
    return *gradients;
  }
};

enum class State : std::uint8_t { inactive, tracked, lost };

struct FacetState {
  State state = State::inactive;
  int reference = 0;           // series position of the reference image
  int x0 = 0, y0 = 0;          // top-left pixel of the facet rectangle in the reference image
  Vec2 offset = Vec2::Zero();  // material point - rectangle centre [px]
  Mat2 f_reference = Mat2::Identity();  // deformation gradient, stage 0 -> reference
  Mat3 warp = Mat3::Identity();         // reference image -> last tracked stage
  Mat3 increment = Mat3::Identity();    // the last stage's motion (absolute coordinates)
  Vec2 position = Vec2::Zero();         // material point at the last tracked stage [px]
  double zncc = 1;
  int stages_on_reference = 0;
  // Standard uncertainty of the displacement since the reference at the last tracked stage,
  // and the summed variances of the reference periods before it (independent increments).
  Vec2 sigma = Vec2::Zero();
  Vec2 variance_before = Vec2::Zero();
};

// A generation of facets: the sites (ix0 .. ix0 + nx - 1, iy0 .. iy0 + ny - 1) of the
// reference grid, seeded at series position `seeded`; its facets are the entries
// begin .. begin + nx * ny - 1 of the tracker's flat facet arrays.
struct Generation {
  int id = 0;
  int seeded = 0;
  int ix0 = 0, iy0 = 0, nx = 0, ny = 0;
  std::size_t begin = 0;
  bool alive = true;  // some facet tracked or recovered at the last stage
  std::size_t size() const { return static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny); }
};

// Texture by the FFT correlator's rule (negligible_variance).
bool textured(const cv::Mat& image, const cv::Rect& rect) {
  cv::Scalar mean, deviation;
  cv::meanStdDev(image(rect), mean, deviation);
  return !negligible_variance(deviation[0] * deviation[0], mean[0]);
}

// A facet's match at one stage, with what its uncertainty and the split-facet test need
// (refined_facet.h).
struct Match {
  bool ok = false;
  Params6 p{};
  double zncc = 0;
  int reference = 0;       // the series position of the reference image it was matched on
  IcgnResult fit;          // the converged refinement
  double attenuation = 1;  // target_noise_attenuation, for the residual noise estimate
  double split = 0;        // split_discrepancy (0 where the test is off)
  Vec2 sigma = Vec2::Zero();
  bool discontinuity = false;
};

}  // namespace

struct LagrangianTracker::Impl {
  const FacetGrid& grid;
  CorrelationParams correlation;
  TrackingParams tracking;
  PhysicalParams physical;
  StrainParams strain;
  FftCorrelator search;
  int width = 0, height = 0;  // facet size
  // The facets of all generations, generation after generation (Generation::begin).
  std::vector<Generation> generations;
  std::vector<Vec2> origin;  // material points where their generation was seeded [px]
  std::vector<FacetState> facets;
  std::map<int, std::shared_ptr<Frame>> references;
  std::shared_ptr<Frame> previous;
  std::vector<Vec2> previous_position;
  std::vector<std::uint8_t> previous_tracked;
  int field_stages_since_update = 0;
  int stages_since_seeding = 0;

  Impl(const FacetGrid& g, const CorrelationParams& c, const TrackingParams& t,
       const PhysicalParams& ph, const StrainParams& s)
      : grid(g),
        correlation(c),
        tracking(t),
        physical(ph),
        strain(s),
        search(CorrelatorParams{g.params().facet_width, g.params().facet_height, c.search_margin,
                                c.subpixel}),
        width(g.params().facet_width),
        height(g.params().facet_height) {}

  Vec2 rectangle_centre(const FacetState& f) const {
    return {f.x0 + 0.5 * (width - 1), f.y0 + 0.5 * (height - 1)};
  }

  // A facet that starts at `position` on the rectangle nearest to material point `at`.
  FacetState placed(const Vec2& at, int position) const {
    FacetState f;
    f.state = State::tracked;
    f.reference = position;
    f.x0 = static_cast<int>(std::lround(at.x() - 0.5 * (width - 1)));
    f.y0 = static_cast<int>(std::lround(at.y() - 0.5 * (height - 1)));
    f.offset = at - rectangle_centre(f);
    f.position = at;
    return f;
  }

  const Generation& generation_of(std::size_t i) const {
    const auto after = std::upper_bound(
        generations.begin(), generations.end(), i,
        [](std::size_t index, const Generation& g) { return index < g.begin; });
    return *std::prev(after);
  }

  bool rectangle_inside(int x0, int y0) const {
    const cv::Size size = grid.image_size();
    return x0 >= 0 && y0 >= 0 && x0 + width <= size.width && y0 + height <= size.height;
  }

  double stage_time(int position) const { return frame_time(physical, position); }

  // Makes the facet's current state (at the stage whose image is `frame`) its new
  // reference: the pixel rectangle nearest to the material point, undeformed. False (and
  // nothing changed) when that rectangle would reach outside the image.
  bool rereference(FacetState& f, int frame) const {
    const int x0 = static_cast<int>(std::lround(f.position.x() - 0.5 * (width - 1)));
    const int y0 = static_cast<int>(std::lround(f.position.y() - 0.5 * (height - 1)));
    if (!rectangle_inside(x0, y0))
      return false;
    f.f_reference = f.warp.topLeftCorner<2, 2>() * f.f_reference;
    f.x0 = x0;
    f.y0 = y0;
    f.offset = f.position - rectangle_centre(f);
    f.warp = Mat3::Identity();
    f.reference = frame;
    f.stages_on_reference = 0;
    f.variance_before += f.sigma.cwiseProduct(f.sigma);
    f.sigma = Vec2::Zero();
    return true;
  }

  bool acceptable(const IcgnResult& r) const {
    return r.ok && r.converged && r.zncc >= correlation.validation.min_zncc;
  }

  // Matches the facets `which` (all with `reference` as their reference image) in
  // `target`: IC-GN from the predicted warp, then for the failures IC-GN from an FFT
  // cross-correlation search around the prediction.
  void match(Frame& reference, const Frame& target, const std::vector<std::size_t>& which,
             std::vector<Match>& out) const {
    if (which.empty())
      return;
    const IcgnRefiner refiner(reference.reference(), target.spline, correlation.icgn);
    const IcgnRefiner halves(reference.reference(), target.spline, split_halves(correlation.icgn));
    const auto accept = [&](const FacetState& f, const IcgnResult& r, Match& m) {
      m.ok = true;
      m.p = r.p;
      m.zncc = r.zncc;
      m.reference = reference.position;
      m.fit = r;
      m.attenuation = target_noise_attenuation(m.p, f.x0 + 0.5 * (width - 1),
                                               f.y0 + 0.5 * (height - 1), width, height);
      if (correlation.validation.split_limit > 0)
        m.split = split_discrepancy(halves, f.x0, f.y0, width, height, r);
    };
    const auto count = static_cast<std::ptrdiff_t>(which.size());
    std::vector<Params6> predicted(which.size());
    std::vector<std::uint8_t> failed(which.size(), 0);
#pragma omp parallel for schedule(dynamic, 16)
    for (std::ptrdiff_t k = 0; k < count; ++k) {
      const FacetState& f = facets[which[k]];
      predicted[k] = relative_params(f.increment * f.warp, rectangle_centre(f));
      const IcgnResult r = refiner.refine(f.x0, f.y0, width, height, predicted[k]);
      if (acceptable(r)) {
        accept(f, r, out[which[k]]);
      } else {
        failed[k] = 1;
      }
    }
    std::vector<std::size_t> retry;
    for (std::size_t k = 0; k < which.size(); ++k) {
      if (failed[k])
        retry.push_back(k);
    }
    if (retry.empty())
      return;
    std::vector<cv::Point2d> centres, shifts;
    std::vector<unsigned char> active(retry.size(), 1);
    for (std::size_t k : retry) {
      const Vec2 c = rectangle_centre(facets[which[k]]);
      centres.emplace_back(c.x(), c.y());
      shifts.emplace_back(predicted[k][0], predicted[k][3]);
    }
    const auto peaks = search.correlate(reference.image, target.image, centres, active, &shifts);
    const auto retries = static_cast<std::ptrdiff_t>(retry.size());
#pragma omp parallel for schedule(dynamic, 4)
    for (std::ptrdiff_t j = 0; j < retries; ++j) {
      const PeakResult& peak = peaks[j];
      if (peak.status != FacetStatus::valid || peak.at_search_edge)
        continue;
      const std::size_t k = retry[j];
      const FacetState& f = facets[which[k]];
      Params6 start = predicted[k];
      start[0] = peak.u;
      start[3] = peak.v;
      IcgnResult r = refiner.refine(f.x0, f.y0, width, height, start);
      if (!acceptable(r))  // the predicted deformation may be what misleads it
        r = refiner.refine(f.x0, f.y0, width, height, {peak.u, 0, 0, peak.v, 0, 0});
      if (acceptable(r))
        accept(f, r, out[which[k]]);
    }
  }

  // Each match's standard uncertainty, from the noise of its two images, and the verdict of
  // its split-facet test (as the Eulerian pair correlator does, refined_facet.h). The
  // residual estimate of the noise is one median over all of the stage's matches: every
  // image of a series comes from the same camera.
  void assess(std::vector<Match>& matches, Frame& target) {
    const UncertaintyParams& u = correlation.uncertainty;
    double noise = u.noise_level;
    const bool from_images = noise < 0 && u.estimator == NoiseEstimator::image;
    if (noise < 0 && !from_images) {
      std::vector<double> residual, ratio, attenuation;
      for (const Match& m : matches) {
        if (!m.ok)
          continue;
        residual.push_back(m.fit.residual_variance);
        ratio.push_back(m.fit.intensity_ratio);
        attenuation.push_back(m.attenuation);
      }
      const std::size_t stride = noise_sample_stride(residual.size());
      std::vector<unsigned char> use(residual.size(), 0);
      for (std::size_t k = 0; k < use.size(); k += stride)
        use[k] = 1;
      noise = residual_noise_level(residual, ratio, attenuation, use);
    }
    for (Match& m : matches) {
      if (!m.ok)
        continue;
      const double noise_reference =
          from_images ? reference_frame(m.reference)->image_noise() : noise;
      const double noise_target = from_images ? target.image_noise() : noise;
      const DisplacementUncertainty sigma =
          refined_uncertainty(m.fit.hessian.data(), m.fit.shape_order, width, height,
                              noise_reference, noise_target, m.fit.intensity_ratio);
      m.sigma = Vec2(sigma.u, sigma.v);
      m.discontinuity = correlation.validation.split_limit > 0 &&
                        splits_at_discontinuity(m.split, sigma, correlation.validation);
    }
  }

  std::shared_ptr<Frame> reference_frame(int position) {
    if (previous && previous->position == position)
      return previous;
    return references.at(position);
  }

  // Facets of facet i's generation whose rectangles overlapped facet i's where they were
  // seeded.
  template <typename Visit>
  void for_overlapping(std::size_t i, Visit visit) const {
    const Generation& g = generation_of(i);
    const std::size_t k = i - g.begin;
    const int ix = static_cast<int>(k % g.nx), iy = static_cast<int>(k / g.nx);
    const int rx = (width - 1) / grid.params().step_x, ry = (height - 1) / grid.params().step_y;
    for (int jy = std::max(0, iy - ry); jy <= std::min(g.ny - 1, iy + ry); ++jy) {
      for (int jx = std::max(0, ix - rx); jx <= std::min(g.nx - 1, ix + rx); ++jx) {
        const std::size_t j = g.begin + static_cast<std::size_t>(jy) * g.nx + jx;
        if (j != i)
          visit(j);
      }
    }
  }

  // Paper A fig. 12: a lost facet's motion from the affine least-squares fit of the
  // motion of the tracked facets that overlapped it. False when too few, collinear, when
  // they do not move as one affine field (the RMS of their positions about the fit above
  // recover_max_residual: neighbours on both sides of a shear band, whose plane would put
  // the facet anywhere between them), or when the recovered facet would not lie wholly
  // inside the image.
  bool recover(std::size_t i, const std::vector<std::uint8_t>& tracked, Vec2& position,
               Mat2& f) const {
    Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
    Eigen::Matrix<double, 3, 2> atb = Eigen::Matrix<double, 3, 2>::Zero();
    int count = 0;
    const double extent = std::max(width, height);
    for_overlapping(i, [&](std::size_t j) {
      if (!tracked[j])
        return;
      const Vec2 d = (origin[j] - origin[i]) / extent;
      const Eigen::Vector3d row(1.0, d.x(), d.y());
      ata += row * row.transpose();
      atb += row * facets[j].position.transpose();
      ++count;
    });
    if (count < std::max(3, tracking.recover_min_neighbours))
      return false;
    const Eigen::LDLT<Eigen::Matrix3d> solver(ata);
    if (solver.info() != Eigen::Success || solver.vectorD().minCoeff() <= 1e-9 * count)
      return false;
    const Eigen::Matrix<double, 3, 2> coeff = solver.solve(atb);
    double residual_sq = 0;
    for_overlapping(i, [&](std::size_t j) {
      if (!tracked[j])
        return;
      const Vec2 d = (origin[j] - origin[i]) / extent;
      const Eigen::Vector3d row(1.0, d.x(), d.y());
      residual_sq += (facets[j].position - coeff.transpose() * row).squaredNorm();
    });
    if (!(std::sqrt(residual_sq / count) <= tracking.recover_max_residual))
      return false;
    position = coeff.row(0).transpose();
    f = coeff.bottomRows<2>().transpose() / extent;
    const cv::Size size = grid.image_size();
    for (double dx : {-0.5 * (width - 1), 0.5 * (width - 1)}) {
      for (double dy : {-0.5 * (height - 1), 0.5 * (height - 1)}) {
        const Vec2 corner = position + f * Vec2(dx, dy);
        if (!(corner.x() >= 0 && corner.y() >= 0 && corner.x() <= size.width - 1.0 &&
              corner.y() <= size.height - 1.0)) {
          return false;
        }
      }
    }
    return true;
  }

  // Per facet of all generations at one stage: tracked, or recovered with its position
  // and deformation gradient.
  struct Outcome {
    std::vector<std::uint8_t> tracked, recovered;
    std::vector<std::uint8_t> discontinuity;  // failed the split-facet test at this stage
    std::vector<Vec2> sigma_reference;        // uncertainty of the displacement since the reference
    // The velocity's uncertainty (tracked_velocity_uncertainty): the previous stage's
    // sigma_reference, and whether this stage was matched on the reference that stage was
    // measured against (not on one moved to it).
    std::vector<Vec2> sigma_before;
    std::vector<std::uint8_t> same_reference;
    std::vector<Vec2> recovered_position;
    std::vector<Mat2> recovered_f;
    void resize(std::size_t n) {
      tracked.resize(n, 0);
      recovered.resize(n, 0);
      discontinuity.resize(n, 0);
      sigma_reference.resize(n, Vec2::Zero());
      sigma_before.resize(n, Vec2::Zero());
      same_reference.resize(n, 0);
      recovered_position.resize(n, Vec2::Zero());
      recovered_f.resize(n, Mat2::Identity());
    }
  };

  int seed(const Frame& frame, Outcome& outcome);
  TrackedStage make_stage(int position, double dt, const Outcome& outcome);
  TrackedField make_field(const Generation& g, double dt, const Outcome& outcome) const;
};

LagrangianTracker::LagrangianTracker(const FacetGrid& grid, const CorrelationParams& correlation,
                                     const TrackingParams& tracking, const PhysicalParams& physical,
                                     const StrainParams& strain)
    : grid_(grid) {
  if (correlation.refinement != Refinement::icgn)
    throw ConfigError("Lagrangian tracking needs IC-GN refinement (the facet shape)");
  if (correlation.integration_k <= 0 || correlation.integration_k % 2 == 0) {
    throw ConfigError("integration matrix size " + std::to_string(correlation.integration_k) +
                      ": must be odd and positive");
  }
  if (!(tracking.update_zncc >= -1 && tracking.update_zncc <= 1))
    throw ConfigError("reference update correlation must lie in [-1, 1]");
  if (!(tracking.update_strain > 0))
    throw ConfigError("reference update strain must be positive");
  if (tracking.update_every < 0)
    throw ConfigError("reference update interval must not be negative");
  if (!(tracking.update_fraction > 0 && tracking.update_fraction <= 1))
    throw ConfigError("reference update fraction must lie in (0, 1]");
  if (tracking.max_references < 1)
    throw ConfigError("at least one reference image must be kept");
  if (!(physical.fps > 0) || !(physical.metres_per_px > 0))
    throw ConfigError("frame rate and scale must be positive");
  const auto& gp = grid.params();
  const cv::Size size = grid.image_size();
  const int window_x = search_window_size(gp.facet_width, correlation.search_margin);
  const int window_y = search_window_size(gp.facet_height, correlation.search_margin);
  if (window_x > size.width || window_y > size.height) {
    throw ConfigError("the search window (facet plus twice the search margin) is larger than the " +
                      std::to_string(size.width) + "x" + std::to_string(size.height) +
                      " px images");
  }
  impl_ = std::make_unique<Impl>(grid, correlation, tracking, physical, strain);
}

LagrangianTracker::~LagrangianTracker() = default;

TrackedStage LagrangianTracker::start(const cv::Mat& frame, int position) {
  CV_Assert(frame.size() == grid_.image_size());
  auto& m = *impl_;
  const std::size_t n = grid_.size();
  m.generations.assign(1, Generation{0, position, 0, 0, grid_.nx(), grid_.ny(), 0, true});
  m.origin.resize(n);
  m.facets.assign(n, FacetState{});
  Impl::Outcome outcome;
  outcome.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    m.origin[i] = Vec2(grid_.centre_x(i), grid_.centre_y(i));
    if (!grid_.active(i))
      continue;
    m.facets[i] = m.placed(m.origin[i], position);
    outcome.tracked[i] = 1;
  }
  m.references.clear();
  m.previous = std::make_shared<Frame>(frame, position);
  m.references[position] = m.previous;
  m.field_stages_since_update = 0;
  m.stages_since_seeding = 0;
  m.previous_position = m.origin;
  m.previous_tracked.assign(n, 0);
  TrackedStage stage = m.make_stage(position, 0.0, outcome);
  m.previous_tracked = outcome.tracked;
  return stage;
}

TrackerCheckpoint LagrangianTracker::checkpoint() const {
  const auto& m = *impl_;
  if (!m.previous)
    throw std::logic_error("LagrangianTracker::checkpoint before start");
  TrackerCheckpoint c;
  c.counters = {m.previous->position, m.field_stages_since_update, m.stages_since_seeding};
  for (const Generation& g : m.generations) {
    c.generations.insert(c.generations.end(),
                         {g.id, g.seeded, g.ix0, g.iy0, g.nx, g.ny, g.alive ? 1 : 0});
  }
  const std::size_t n = m.facets.size();
  c.facet_ints.reserve(n * TrackerCheckpoint::kIntsPerFacet);
  c.facet_reals.reserve(n * TrackerCheckpoint::kRealsPerFacet);
  for (std::size_t i = 0; i < n; ++i) {
    const FacetState& f = m.facets[i];
    c.facet_ints.insert(c.facet_ints.end(),
                        {static_cast<std::int32_t>(f.state), m.previous_tracked[i], f.reference,
                         f.x0, f.y0, f.stages_on_reference});
    const Mat2& r = f.f_reference;
    // All nine entries of the 3 x 3 maps: an inverse composed into them leaves the last
    // row a rounding away from (0, 0, 1), and the resumed run must carry on from the
    // same bits.
    c.facet_reals.insert(c.facet_reals.end(),
                         {m.origin[i].x(), m.origin[i].y(), f.offset.x(), f.offset.y(), r(0, 0),
                          r(0, 1), r(1, 0), r(1, 1)});
    for (const Mat3* map : {&f.warp, &f.increment}) {
      for (int row = 0; row < 3; ++row) {
        for (int col = 0; col < 3; ++col)
          c.facet_reals.push_back((*map)(row, col));
      }
    }
    c.facet_reals.insert(c.facet_reals.end(),
                         {f.position.x(), f.position.y(), m.previous_position[i].x(),
                          m.previous_position[i].y(), f.zncc, f.sigma.x(), f.sigma.y(),
                          f.variance_before.x(), f.variance_before.y()});
  }
  return c;
}

void LagrangianTracker::resume(const TrackerCheckpoint& c,
                               const std::function<cv::Mat(int)>& frame) {
  auto& m = *impl_;
  const auto bad = [](const std::string& what) {
    throw InputError("the saved tracking state " + what);
  };
  if (c.counters.size() != TrackerCheckpoint::kCounters || c.generations.empty() ||
      c.generations.size() % TrackerCheckpoint::kIntsPerGeneration != 0) {
    bad("is incomplete");
  }
  std::vector<Generation> generations;
  std::size_t n = 0;
  for (std::size_t k = 0; k < c.generations.size(); k += TrackerCheckpoint::kIntsPerGeneration) {
    const std::int32_t* v = &c.generations[k];
    const Generation g{v[0], v[1], v[2], v[3], v[4], v[5], n, v[6] != 0};
    if (g.ix0 < 0 || g.iy0 < 0 || g.nx < 1 || g.ny < 1 || g.ix0 + g.nx > grid_.nx() ||
        g.iy0 + g.ny > grid_.ny()) {
      bad("has a generation outside the facet grid");
    }
    n += g.size();
    generations.push_back(g);
  }
  const Generation& first = generations.front();
  if (first.nx != grid_.nx() || first.ny != grid_.ny())
    bad("belongs to another facet grid");
  if (c.facet_ints.size() != n * TrackerCheckpoint::kIntsPerFacet ||
      c.facet_reals.size() != n * TrackerCheckpoint::kRealsPerFacet) {
    bad("does not match its generations");
  }
  m.generations = std::move(generations);
  m.origin.resize(n);
  m.facets.assign(n, FacetState{});
  m.previous_position.resize(n);
  m.previous_tracked.resize(n);
  std::vector<int> positions;
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t* v = &c.facet_ints[i * TrackerCheckpoint::kIntsPerFacet];
    const double* r = &c.facet_reals[i * TrackerCheckpoint::kRealsPerFacet];
    if (v[0] < 0 || v[0] > static_cast<std::int32_t>(State::lost))
      bad("holds an unknown facet state");
    FacetState& f = m.facets[i];
    f.state = static_cast<State>(v[0]);
    m.previous_tracked[i] = v[1] != 0 ? 1 : 0;
    f.reference = v[2];
    f.x0 = v[3];
    f.y0 = v[4];
    f.stages_on_reference = v[5];
    m.origin[i] = Vec2(r[0], r[1]);
    f.offset = Vec2(r[2], r[3]);
    f.f_reference << r[4], r[5], r[6], r[7];
    f.warp << r[8], r[9], r[10], r[11], r[12], r[13], r[14], r[15], r[16];
    f.increment << r[17], r[18], r[19], r[20], r[21], r[22], r[23], r[24], r[25];
    f.position = Vec2(r[26], r[27]);
    m.previous_position[i] = Vec2(r[28], r[29]);
    f.zncc = r[30];
    f.sigma = Vec2(r[31], r[32]);
    f.variance_before = Vec2(r[33], r[34]);
    if (f.state == State::tracked) {
      if (!m.rectangle_inside(f.x0, f.y0))
        bad("has a facet outside the image");
      positions.push_back(f.reference);
    }
  }
  const int last = static_cast<int>(c.counters[0]);
  m.field_stages_since_update = static_cast<int>(c.counters[1]);
  m.stages_since_seeding = static_cast<int>(c.counters[2]);
  const auto load = [&](int position) {
    const cv::Mat image = frame(position);
    CV_Assert(image.size() == grid_.image_size());
    return std::make_shared<Frame>(image, position);
  };
  m.previous = load(last);
  m.references.clear();
  for (const int position : positions) {
    if (position > last)
      bad("refers to a frame after its last stage");
    if (!m.references.count(position))
      m.references[position] = position == last ? m.previous : load(position);
  }
}

TrackedStage LagrangianTracker::track(const cv::Mat& frame, int position) {
  auto& m = *impl_;
  if (!m.previous)
    throw std::logic_error("LagrangianTracker::track before start");
  if (position <= m.previous->position)
    throw std::logic_error("LagrangianTracker::track: stages must advance");
  CV_Assert(frame.size() == grid_.image_size());
  const std::size_t n = m.facets.size();
  auto current = std::make_shared<Frame>(frame, position);

  // Matches against each facet's own reference, grouped by reference image.
  std::vector<Match> matches(n);
  std::map<int, std::vector<std::size_t>> groups;
  for (std::size_t i = 0; i < n; ++i) {
    if (m.facets[i].state == State::tracked)
      groups[m.facets[i].reference].push_back(i);
  }
  for (auto& [reference, which] : groups)
    m.match(*m.reference_frame(reference), *current, which, matches);

  // The failures once more from a reference moved to the previous stage.
  std::vector<std::size_t> retry;
  for (std::size_t i = 0; i < n; ++i) {
    FacetState& f = m.facets[i];
    if (f.state != State::tracked || matches[i].ok)
      continue;
    if (f.reference != m.previous->position && m.rereference(f, m.previous->position)) {
      retry.push_back(i);
    } else {
      f.state = State::lost;
    }
  }
  m.match(*m.previous, *current, retry, matches);
  m.assess(matches, *current);

  Impl::Outcome outcome;
  outcome.resize(n);
  std::vector<std::uint8_t>& tracked = outcome.tracked;
  std::vector<std::uint8_t> wants_update(n, 0);
  std::size_t tracked_count = 0, asking = 0;
  for (std::size_t i = 0; i < n; ++i) {
    FacetState& f = m.facets[i];
    if (f.state != State::tracked)
      continue;
    if (!matches[i].ok) {
      f.state = State::lost;
      continue;
    }
    // A facet across a discontinuity has no one warp: it is not tracked on with a wrong
    // value but lost, and recovery may rebuild it from neighbours that agree.
    if (matches[i].discontinuity) {
      f.state = State::lost;
      outcome.discontinuity[i] = 1;
      continue;
    }
    const Mat3 warp = absolute_warp(matches[i].p, m.rectangle_centre(f));
    f.increment = warp * f.warp.inverse();
    f.warp = warp;
    f.position = (warp * (m.rectangle_centre(f) + f.offset).homogeneous()).head<2>();
    f.zncc = matches[i].zncc;
    outcome.sigma_before[i] = f.sigma;
    outcome.same_reference[i] = matches[i].reference != m.previous->position ? 1 : 0;
    f.sigma = matches[i].sigma;
    outcome.sigma_reference[i] = f.sigma;
    ++f.stages_on_reference;
    tracked[i] = 1;
    ++tracked_count;
    const bool ask =
        f.zncc < m.tracking.update_zncc ||
        distortion(warp.topLeftCorner<2, 2>()) > m.tracking.update_strain ||
        (m.tracking.update_every > 0 && f.stages_on_reference >= m.tracking.update_every);
    wants_update[i] = ask ? 1 : 0;
    asking += ask ? 1 : 0;
  }

  // Reference updates to this stage.
  int updates = 0;
  const bool field_scope = m.tracking.scope == TrackingParams::Scope::field;
  ++m.field_stages_since_update;
  const bool field_update =
      field_scope && tracked_count > 0 &&
      (static_cast<double>(asking) >=
           m.tracking.update_fraction * static_cast<double>(tracked_count) ||
       (m.tracking.update_every > 0 && m.field_stages_since_update >= m.tracking.update_every));
  if (field_update)
    m.field_stages_since_update = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!tracked[i] || !(field_scope ? field_update : wants_update[i] != 0))
      continue;
    updates += m.rereference(m.facets[i], position) ? 1 : 0;
  }
  // Bounded memory: the facets of the oldest references move to this stage.
  for (;;) {
    std::map<int, std::size_t> in_use;
    for (std::size_t i = 0; i < n; ++i) {
      if (m.facets[i].state == State::tracked)
        ++in_use[m.facets[i].reference];
    }
    if (static_cast<int>(in_use.size()) <= m.tracking.max_references)
      break;
    const int oldest = in_use.begin()->first;
    for (std::size_t i = 0; i < n; ++i) {
      FacetState& f = m.facets[i];
      if (f.state != State::tracked || f.reference != oldest)
        continue;
      if (m.rereference(f, position)) {
        ++updates;
      } else {
        f.state = State::lost;  // its reference image is dropped: it cannot go on
        tracked[i] = 0;
      }
    }
  }
  // Frames still referenced, and this one for the next stage.
  std::map<int, std::shared_ptr<Frame>> kept;
  for (std::size_t i = 0; i < n; ++i) {
    const FacetState& f = m.facets[i];
    if (f.state != State::tracked || kept.count(f.reference))
      continue;
    kept[f.reference] = f.reference == position ? current : m.reference_frame(f.reference);
  }
  m.references = std::move(kept);

  // Recovery of lost facets from their tracked neighbours.
  if (m.tracking.recover) {
    const auto count = static_cast<std::ptrdiff_t>(n);
#pragma omp parallel for schedule(dynamic, 16)
    for (std::ptrdiff_t i = 0; i < count; ++i) {
      if (m.facets[i].state != State::lost)
        continue;
      outcome.recovered[i] = m.recover(static_cast<std::size_t>(i), tracked,
                                       outcome.recovered_position[i], outcome.recovered_f[i])
                                 ? 1
                                 : 0;
    }
  }

  // New facets where the material carries none.
  int seeded = 0;
  if (m.tracking.seed && ++m.stages_since_seeding >= m.tracking.seed_every) {
    seeded = m.seed(*current, outcome);
    if (seeded > 0) {
      m.stages_since_seeding = 0;
      m.references[position] = current;
    }
  }

  const double dt = frame_interval(m.physical, m.previous->position, position);
  TrackedStage stage = m.make_stage(position, dt, outcome);
  stage.reference_updates = updates;
  stage.seeded_facets = seeded;
  for (std::size_t i = 0; i < m.facets.size(); ++i) {
    if (outcome.tracked[i])
      m.previous_position[i] = m.facets[i].position;
  }
  m.previous_tracked = outcome.tracked;
  m.previous = current;
  return stage;
}

int LagrangianTracker::Impl::seed(const Frame& frame, Outcome& outcome) {
  // Sites with a tracked or recovered material point within seed_gap steps.
  const int nx = grid.nx(), ny = grid.ny();
  const double sx = grid.params().step_x, sy = grid.params().step_y;
  const double cx = grid.centre_x(0), cy = grid.centre_y(0);
  const double gap = tracking.seed_gap;
  std::vector<std::uint8_t> covered(grid.size(), 0);
  for (std::size_t i = 0; i < facets.size(); ++i) {
    if (!outcome.tracked[i] && !outcome.recovered[i])
      continue;
    const Vec2& p = outcome.tracked[i] ? facets[i].position : outcome.recovered_position[i];
    const double gx = (p.x() - cx) / sx, gy = (p.y() - cy) / sy;
    const int x_from = std::max(0, static_cast<int>(std::ceil(gx - gap)));
    const int x_to = std::min(nx - 1, static_cast<int>(std::floor(gx + gap)));
    const int y_from = std::max(0, static_cast<int>(std::ceil(gy - gap)));
    const int y_to = std::min(ny - 1, static_cast<int>(std::floor(gy + gap)));
    for (int iy = y_from; iy <= y_to; ++iy) {
      for (int ix = x_from; ix <= x_to; ++ix)
        covered[grid.index(ix, iy)] = 1;
    }
  }
  // The uncovered sites with texture, row by row.
  std::vector<std::size_t> sites;
  for (int iy = 0; iy < ny; ++iy) {
    for (int ix = 0; ix < nx; ++ix) {
      const std::size_t site = grid.index(ix, iy);
      if (covered[site] || !grid.active(site))
        continue;
      const FacetState f = placed(Vec2(grid.centre_x(site), grid.centre_y(site)), frame.position);
      if (rectangle_inside(f.x0, f.y0) &&
          textured(frame.image, cv::Rect(f.x0, f.y0, width, height))) {
        sites.push_back(site);
      }
    }
  }
  if (sites.empty() || static_cast<int>(sites.size()) < tracking.seed_min_facets)
    return 0;

  // One generation per band of rows whose bounding rectangle the sites fill at least half:
  // material entering along two edges (an L) would otherwise make a generation the size
  // of the whole grid, in memory and in the file.
  struct Band {
    int ix0, iy0, ix1, iy1;
    std::size_t first, count;  // its entries of `sites`
    double fill() const {
      return static_cast<double>(count) / ((ix1 - ix0 + 1.0) * (iy1 - iy0 + 1.0));
    }
  };
  std::vector<Band> bands;
  for (std::size_t k = 0; k < sites.size();) {
    const int iy = static_cast<int>(sites[k] / nx);
    Band row{nx, iy, -1, iy, k, 0};
    for (; k < sites.size() && static_cast<int>(sites[k] / nx) == iy; ++k, ++row.count) {
      row.ix0 = std::min(row.ix0, static_cast<int>(sites[k] % nx));
      row.ix1 = std::max(row.ix1, static_cast<int>(sites[k] % nx));
    }
    if (!bands.empty() && bands.back().iy1 == iy - 1) {
      Band merged = bands.back();
      merged.ix0 = std::min(merged.ix0, row.ix0);
      merged.ix1 = std::max(merged.ix1, row.ix1);
      merged.iy1 = iy;
      merged.count += row.count;
      if (merged.fill() >= 0.5) {
        bands.back() = merged;
        continue;
      }
    }
    bands.push_back(row);
  }

  for (const Band& band : bands) {
    const Generation g{generations.back().id + 1,
                       frame.position,
                       band.ix0,
                       band.iy0,
                       band.ix1 - band.ix0 + 1,
                       band.iy1 - band.iy0 + 1,
                       facets.size(),
                       true};
    const std::size_t end = g.begin + g.size();
    origin.resize(end);
    facets.resize(end);
    previous_position.resize(end, Vec2::Zero());
    previous_tracked.resize(end, 0);  // no velocity at the stage a facet is seeded
    outcome.resize(end);
    for (std::size_t k = 0; k < g.size(); ++k) {
      const int ix = g.ix0 + static_cast<int>(k % g.nx), iy = g.iy0 + static_cast<int>(k / g.nx);
      const std::size_t site = grid.index(ix, iy);
      origin[g.begin + k] = Vec2(grid.centre_x(site), grid.centre_y(site));
    }
    for (std::size_t k = band.first; k < band.first + band.count; ++k) {
      const int ix = static_cast<int>(sites[k] % nx), iy = static_cast<int>(sites[k] / nx);
      const std::size_t i = g.begin + static_cast<std::size_t>(iy - g.iy0) * g.nx + (ix - g.ix0);
      facets[i] = placed(origin[i], frame.position);
      outcome.tracked[i] = 1;
    }
    generations.push_back(g);
  }
  return static_cast<int>(sites.size());
}

TrackedStage LagrangianTracker::Impl::make_stage(int position, double dt,
                                                 const Outcome& outcome) {
  TrackedStage s;
  static_cast<TrackedField&>(s) = make_field(generations.front(), dt, outcome);
  s.stage = position;
  s.time = stage_time(position);
  s.dt = dt;
  for (std::size_t k = 1; k < generations.size(); ++k) {
    Generation& g = generations[k];
    if (!g.alive)
      continue;
    const std::size_t end = g.begin + g.size();
    g.alive = false;
    for (std::size_t i = g.begin; i < end && !g.alive; ++i)
      g.alive = outcome.tracked[i] || outcome.recovered[i];
    if (g.alive)
      s.generations.push_back(make_field(g, dt, outcome));
  }
  return s;
}

TrackedField LagrangianTracker::Impl::make_field(const Generation& gen, double dt,
                                                 const Outcome& outcome) const {
  const std::size_t n = gen.size();
  // This generation's entries of the flat per-facet arrays.
  const auto slice = [&](const std::vector<std::uint8_t>& all) {
    return std::vector<std::uint8_t>(all.begin() + static_cast<std::ptrdiff_t>(gen.begin),
                                     all.begin() + static_cast<std::ptrdiff_t>(gen.begin + n));
  };
  const std::vector<std::uint8_t> tracked = slice(outcome.tracked);  // fit_gradient's mask
  const std::uint8_t* recovered = outcome.recovered.data() + gen.begin;
  const Vec2* recovered_position = outcome.recovered_position.data() + gen.begin;
  const Mat2* recovered_f = outcome.recovered_f.data() + gen.begin;
  const Vec2* seeded_at = origin.data() + gen.begin;
  const FacetState* state = facets.data() + gen.begin;
  const Vec2* last_position = previous_position.data() + gen.begin;
  const std::uint8_t* last_tracked = previous_tracked.data() + gen.begin;

  TrackedField s;
  s.generation = gen.id;
  s.seeded = gen.seeded;
  s.ix0 = gen.ix0;
  s.iy0 = gen.iy0;
  s.nx = gen.nx;
  s.ny = gen.ny;
  s.status.assign(n, FacetStatus::masked);
  s.x0.resize(n);
  s.y0.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    s.x0[i] = seeded_at[i].x();
    s.y0[i] = seeded_at[i].y();
  }

  for (auto* v : {&s.x,   &s.y,   &s.ux,      &s.uy,      &s.fxx,     &s.fxy,      &s.fyx,
                  &s.fyy, &s.exx, &s.eyy,     &s.exy,     &s.eng_xx,  &s.eng_yy,   &s.eng_shear,
                  &s.vx,  &s.vy,  &s.rate_xx, &s.rate_yy, &s.rate_xy, &s.vorticity}) {
    v->assign(n, kNaN);
  }
  for (auto* v : {&s.sigma_ux, &s.sigma_uy, &s.sigma_ux_reference, &s.sigma_uy_reference,
                  &s.sigma_vx, &s.sigma_vy})
    v->assign(n, kNaN);
  s.zncc.assign(n, 0.0f);
  s.reference_stage.assign(n, -1);
  const std::uint8_t* discontinuity = outcome.discontinuity.data() + gen.begin;
  const Vec2* sigma_reference = outcome.sigma_reference.data() + gen.begin;
  const Vec2* sigma_before = outcome.sigma_before.data() + gen.begin;
  const std::uint8_t* same_reference = outcome.same_reference.data() + gen.begin;

  // Positions and the facets' own deformation gradients.
  for (std::size_t i = 0; i < n; ++i) {
    const FacetState& f = state[i];
    Vec2 x;
    Mat2 grad;
    if (tracked[i]) {
      s.status[i] = FacetStatus::valid;
      x = f.position;
      grad = f.warp.topLeftCorner<2, 2>() * f.f_reference;
      s.zncc[i] = static_cast<float>(f.zncc);
      s.reference_stage[i] = f.reference;
      // Within a reference period the displacement is measured against one image: its
      // uncertainty is the stage's own; the periods before it add in quadrature. (A
      // reference moved to this stage has moved this stage's variance into
      // variance_before already.)
      const Vec2 total = f.variance_before + f.sigma.cwiseProduct(f.sigma);
      s.sigma_ux[i] = std::sqrt(total.x());
      s.sigma_uy[i] = std::sqrt(total.y());
      s.sigma_ux_reference[i] = sigma_reference[i].x();
      s.sigma_uy_reference[i] = sigma_reference[i].y();
    } else if (recovered[i]) {
      s.status[i] = FacetStatus::recovered;
      x = recovered_position[i];
      grad = recovered_f[i];
    } else {
      if (discontinuity[i])
        s.status[i] = FacetStatus::discontinuity;
      else if (f.state != State::inactive)
        s.status[i] = FacetStatus::lost;
      continue;
    }
    s.ux[i] = x.x() - seeded_at[i].x();
    s.uy[i] = x.y() - seeded_at[i].y();
    s.fxx[i] = grad(0, 0);
    s.fxy[i] = grad(0, 1);
    s.fyx[i] = grad(1, 0);
    s.fyy[i] = grad(1, 1);
  }

  // Velocity between the previous stage and this one, for facets tracked at both.
  std::vector<std::uint8_t> moving(n, 0);
  std::vector<double> mid_x(n, 0.0), mid_y(n, 0.0);
  if (dt > 0) {
    const double to_velocity = physical.metres_per_px / dt;
    for (std::size_t i = 0; i < n; ++i) {
      if (!tracked[i] || !last_tracked[i])
        continue;
      const Vec2 d = state[i].position - last_position[i];
      const Vec2 mid = 0.5 * (state[i].position + last_position[i]);
      s.vx[i] = d.x() * to_velocity;
      s.vy[i] = (physical.y_up ? -d.y() : d.y()) * to_velocity;
      s.sigma_vx[i] = tracked_velocity_uncertainty(sigma_reference[i].x(), sigma_before[i].x(),
                                                   same_reference[i] != 0, to_velocity);
      s.sigma_vy[i] = tracked_velocity_uncertainty(sigma_reference[i].y(), sigma_before[i].y(),
                                                   same_reference[i] != 0, to_velocity);
      mid_x[i] = (mid.x() - physical.origin_x) * physical.metres_per_px;
      const double my = (mid.y() - physical.origin_y) * physical.metres_per_px;
      mid_y[i] = physical.y_up ? -my : my;
      moving[i] = 1;
    }
  }

  // The integration matrix over the output fields, each over the facets where it is
  // defined.
  if (correlation.integration_k > 1) {
    Field defined(gen.nx, gen.ny);
    for (std::size_t i = 0; i < n; ++i)
      defined.status[i] = std::isnan(s.ux[i]) ? FacetStatus::lost : FacetStatus::valid;
    defined.spacing_x = grid.params().step_x;
    defined.spacing_y = grid.params().step_y;
    for (auto* v : {&s.sigma_ux, &s.sigma_uy, &s.sigma_ux_reference, &s.sigma_uy_reference})
      apply_integration_matrix_uncertainty(*v, defined, correlation.integration_k, width, height);
    for (auto* v : {&s.ux, &s.uy, &s.fxx, &s.fxy, &s.fyx, &s.fyy})
      apply_integration_matrix(*v, defined, correlation.integration_k);
    for (std::size_t i = 0; i < n; ++i)
      defined.status[i] = moving[i] ? FacetStatus::valid : FacetStatus::lost;
    for (auto* v : {&s.vx, &s.vy})
      apply_integration_matrix(*v, defined, correlation.integration_k);
    // The velocity's sigma is averaged over the facets its value is: those tracked at both
    // stages.
    for (auto* v : {&s.sigma_vx, &s.sigma_vy})
      apply_integration_matrix_uncertainty(*v, defined, correlation.integration_k, width, height);
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (std::isnan(s.ux[i]))
      continue;
    s.x[i] = seeded_at[i].x() + s.ux[i];
    s.y[i] = seeded_at[i].y() + s.uy[i];
  }

  // Strain: the facets' own gradients, or the plane fit of the current positions over
  // the reference positions (tracked facets only: recovered ones are already a fit).
  std::vector<double> gxx = s.fxx, gxy = s.fxy, gyx = s.fyx, gyy = s.fyy;
  if (tracking.strain_source == TrackingParams::StrainSource::fit) {
    std::vector<double> x0(n), y0(n), xs(n, 0.0), ys(n, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      x0[i] = seeded_at[i].x();
      y0[i] = seeded_at[i].y();
      if (tracked[i]) {
        xs[i] = s.x[i];
        ys[i] = s.y[i];
      }
    }
    const GradientField g = fit_gradient(gen.nx, gen.ny, x0, y0, xs, ys, tracked, strain);
    for (std::size_t i = 0; i < n; ++i) {
      const bool use = g.defined[i] != 0;
      if (!use && s.status[i] != FacetStatus::recovered) {
        gxx[i] = kNaN;
        continue;
      }
      if (use) {
        gxx[i] = g.dudx[i];
        gxy[i] = g.dudy[i];
        gyx[i] = g.dvdx[i];
        gyy[i] = g.dvdy[i];
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (std::isnan(gxx[i]))
      continue;
    Mat2 f;
    f << gxx[i], gxy[i], gyx[i], gyy[i];
    const Mat2 e = green_lagrange(f);
    s.exx[i] = e(0, 0);
    s.eyy[i] = e(1, 1);
    s.exy[i] = e(0, 1);
    const double stretch_x = std::sqrt(1.0 + 2.0 * e(0, 0));
    const double stretch_y = std::sqrt(1.0 + 2.0 * e(1, 1));
    s.eng_xx[i] = stretch_x - 1.0;
    s.eng_yy[i] = stretch_y - 1.0;
    s.eng_shear[i] = std::asin(std::clamp(2.0 * e(0, 1) / (stretch_x * stretch_y), -1.0, 1.0));
  }

  // Strain rate and vorticity from the velocities at the mid-positions.
  if (dt > 0) {
    std::vector<double> vx(n, 0.0), vy(n, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      if (moving[i]) {
        vx[i] = s.vx[i];
        vy[i] = s.vy[i];
      }
    }
    const StrainField rate = fit_strain(gen.nx, gen.ny, mid_x, mid_y, vx, vy, moving, strain);
    for (std::size_t i = 0; i < n; ++i) {
      if (!rate.defined[i])
        continue;
      s.rate_xx[i] = rate.exx[i];
      s.rate_yy[i] = rate.eyy[i];
      s.rate_xy[i] = rate.exy[i];
      s.vorticity[i] = rate.vorticity[i];
    }
  }
  return s;
}

}  // namespace grainflow::dic
