#pragma once
// The Lagrangian mode (paper A, section 3 and figures 10-13): facets defined on the
// reference stage follow the material through the series. Stage n of facet i is matched
// against the facet's current reference stage r by IC-GN with the first-order shape
// function (icgn.h), starting from the predicted warp (the last stage's motion applied
// once more); the displacement of the facet's material point accumulates through the
// reference updates.
//
// Per facet the tracker keeps: the reference stage r, the facet's pixel rectangle in that
// image, the tracked material point (the facet centre of stage 0) as an offset from the
// rectangle's centre, the deformation gradient F_r accumulated from stage 0 to r and the
// affine warp A (reference image -> stage n image). The total deformation gradient is
// F = grad(A) F_r, the current position x = A (c + offset).
//
// Reference updating: after a facet is matched at stage n its reference moves to n when
// its correlation is below `update_zncc`, when the largest principal Green-Lagrange
// strain of its warp (the distortion relative to the reference) exceeds `update_strain`,
// or every `update_every` stages; per facet, or for the whole field once at least
// `update_fraction` of the tracked facets ask for it. The new reference facet is the
// rectangle nearest to the material point in image n, undeformed.
//
// A facet that fails (IC-GN not converged, correlation below the validation limit, warp
// leaving the image) is retried from an FFT cross-correlation search around the
// prediction, then from a reference moved to stage n - 1; when all fail it is lost for
// good. A lost facet whose overlapping neighbours (facets of the reference grid whose
// rectangles overlapped it) are tracked gets its position and deformation from the
// affine least-squares fit of their motion (paper A fig. 12) and is flagged recovered,
// but only where the recovered facet lies wholly inside the image: material that has
// left the field of view stays lost and carries no values.
//
// Uncertainty and discontinuities (as in the Eulerian mode, refined_facet.h): each match
// gets the standard uncertainty of its displacement since the reference stage from its
// IC-GN Hessian and the image noise (uncertainty.h; the residual estimate one median over
// the stage's matches). The accumulated displacement's uncertainty adds the reference
// periods in quadrature: within a period every stage is measured against the same
// reference image, so its uncertainty is that stage's own; at a reference update the
// period's last value is frozen into the sum (the errors of different periods are
// independent). The velocity's uncertainty comes from the two stages' uncertainties
// since the reference (tracked_velocity_uncertainty, uncertainty.h): in quadrature where
// both were measured against one reference image, this stage's alone where it was matched
// on a reference moved to the previous stage; after the k x k matrix, averaged over the
// facets the velocity is. With `validation.split_limit` > 0 a match whose halves disagree
// (split-facet test) is not tracked on: the facet is flagged discontinuity at that stage,
// lost from then on, and may be recovered like any lost facet.
//
// Seeding (optional, `seed`): material that enters the field of view, or a region whose
// facets were lost, carries no facet. Every `seed_every` stages the sites of the reference
// grid (ROI and mask as at stage 0) that no tracked or recovered facet lies near (no
// material point within `seed_gap` grid steps in x and y) and whose facet rectangle has
// texture in the current image become new generations of facets, seeded at that stage:
// each its own reference grid (the bounding rectangle of a band of rows of new sites that
// fills it at least half), its displacement and deformation counted from the stage it
// was seeded at. A generation is tracked, updated and recovered like the first one
// (recovery from neighbours of its own generation) and is dropped from the output once
// none of its facets is tracked or recovered.
//
// Resume: checkpoint() gives the whole state after a stage as plain arrays, resume()
// goes on from it (the reference images read again), to the same bits.
//
// Fields per stage: current positions, accumulated displacement, the deformation
// gradient, Green-Lagrange strain E = (F^T F - I) / 2 and engineering strain (fibre
// stretch minus one along x and y, and the engineering shear: the decrease of the right
// angle between the x and y fibres) from either IC-GN's gradients or a local plane fit of
// the current positions over the reference positions (strain.h), the velocity between
// stages n - 1 and n at the mid-positions with its strain rate and vorticity, and the
// k x k integration matrix over the output fields (never over the tracking state).
//
// Threading: the tracker is used from one thread; each stage's facet loops run with
// OpenMP. Results do not depend on the thread count.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "grainflow/dic/correlator.h"
#include "grainflow/dic/eulerian.h"
#include "grainflow/dic/facet_grid.h"
#include "grainflow/dic/field.h"
#include "grainflow/dic/strain.h"

namespace grainflow::dic {

struct TrackingParams {
  enum class Scope { facet, field };
  enum class StrainSource { fit, icgn };
  Scope scope = Scope::facet;
  double update_zncc = 0.9;       // reference update below this correlation [-]
  double update_strain = 0.1;     // ... or above this distortion from the reference [-]
  int update_every = 0;           // ... or every N stages (0: never on a count)
  double update_fraction = 0.05;  // field scope: share of tracked facets that must ask
  int max_references = 16;        // reference images kept at once (facet scope)
  bool recover = true;            // rebuild lost facets from overlapping neighbours
  int recover_min_neighbours = 3;
  // Largest RMS of the neighbours' positions about their affine fit for a recovery [px].
  double recover_max_residual = 0.1;
  StrainSource strain_source = StrainSource::fit;
  bool seed = false;         // seed new facets into material no facet covers
  int seed_every = 10;       // look for such material every N stages
  double seed_gap = 1.0;     // a site is uncovered when no material point is this near [steps]
  int seed_min_facets = 10;  // fewer uncovered sites than this wait for the next look
};
TrackingParams::Scope tracking_scope_from_name(const std::string& name);  // ConfigError
std::string tracking_scope_name(TrackingParams::Scope scope);
TrackingParams::StrainSource strain_source_from_name(const std::string& name);  // ConfigError
std::string strain_source_name(TrackingParams::StrainSource source);

// One generation of tracked facets at one stage, row-major ny x nx over the sites
// (ix0 .. ix0 + nx - 1, iy0 .. iy0 + ny - 1) of the reference facet grid. Status: valid
// (tracked), recovered, lost, discontinuity (lost at this stage by the split-facet test), or
// masked (never active: outside the ROI or mask, or a site
// this generation did not seed). Displacement and deformation count from the stage the
// generation was seeded at (`seeded`; the first stage for the reference grid). Values
// of lost and masked facets are NaN, as are velocity and strain rate where they are not
// defined (the first stage of a generation, a facet not tracked at both stages, no plane
// fit).
struct TrackedField {
  int generation = 0;  // 0: the reference grid; then 1, 2, ... in seeding order
  int seeded = 0;      // series position of the generation's first stage
  int ix0 = 0, iy0 = 0, nx = 0, ny = 0;
  std::vector<FacetStatus> status;
  std::vector<double> x0, y0;                     // reference position (the site) [px]
  std::vector<double> x, y;                       // current position of the material point [px]
  std::vector<double> ux, uy;                     // accumulated displacement since seeded [px]
  std::vector<double> sigma_ux, sigma_uy;         // its standard uncertainty [px] (tracked only)
  // The standard uncertainty of the displacement since the facet's reference stage, from
  // this stage's IC-GN fit [px] (tracked only; 0 at the stage a facet is seeded).
  std::vector<double> sigma_ux_reference, sigma_uy_reference;
  std::vector<double> fxx, fxy, fyx, fyy;         // deformation gradient since seeded [-]
  std::vector<double> exx, eyy, exy;              // Green-Lagrange strain [-]
  std::vector<double> eng_xx, eng_yy, eng_shear;  // engineering strain [-]
  std::vector<double> vx, vy;                     // velocity (n-1, n) [m/s], physical axes
  // Its standard uncertainty [m/s] (tracked_velocity_uncertainty, uncertainty.h; NaN where
  // the velocity is).
  std::vector<double> sigma_vx, sigma_vy;
  std::vector<double> rate_xx, rate_yy, rate_xy, vorticity;  // [1/s]
  std::vector<float> zncc;
  std::vector<std::int32_t> reference_stage;  // the facet's reference image (-1: none)
  std::size_t size() const { return status.size(); }
  std::size_t count(FacetStatus s) const;
};

// A stage: the reference grid's field (the base, ny x nx like the facet grid) and the
// seeded generations still tracked, oldest first.
struct TrackedStage : TrackedField {
  int stage = 0;              // position in the image series
  double time = 0;            // [s]
  double dt = 0;              // time since the previous stage [s] (0 at stage 0)
  int reference_updates = 0;  // facets whose reference moved to this stage
  int seeded_facets = 0;      // facets seeded at this stage
  std::vector<TrackedField> generations;
  // Facets with status `s` over all generations.
  std::size_t count_all(FacetStatus s) const;
};

// Everything the tracker needs to go on after a stage (a killed run resumed,
// TrackingResultWriter::checkpoint): plain arrays so that any file can hold them.
struct TrackerCheckpoint {
  static constexpr int kCounters = 3;             // last stage, stages since a field update / a seeding
  static constexpr int kIntsPerGeneration = 7;    // id, seeded, ix0, iy0, nx, ny, alive
  static constexpr int kIntsPerFacet = 6;         // state, tracked before, reference, x0, y0, stages on it
  // origin, offset, F_ref, warp, increment, positions, zncc, sigma, variance before
  static constexpr int kRealsPerFacet = 35;
  std::int64_t stages = 0;  // stages finished when it was taken
  std::vector<std::int64_t> counters;
  std::vector<std::int32_t> generations, facet_ints;
  std::vector<double> facet_reals;
};

class LagrangianTracker {
 public:
  // `grid` must outlive the tracker. ConfigError for inconsistent parameters (refinement
  // other than IC-GN, even integration_k, limits out of range).
  LagrangianTracker(const FacetGrid& grid, const CorrelationParams& correlation,
                    const TrackingParams& tracking, const PhysicalParams& physical,
                    const StrainParams& strain);
  ~LagrangianTracker();
  LagrangianTracker(const LagrangianTracker&) = delete;
  LagrangianTracker& operator=(const LagrangianTracker&) = delete;

  // The reference stage: frame `position` of the series (CV_32F of the grid's size).
  TrackedStage start(const cv::Mat& frame, int position);
  // The next stage (positions must increase). Requires start() first.
  TrackedStage track(const cv::Mat& frame, int position);

  // The state after the last stage (requires start() first); `stages` is left for the
  // caller to fill.
  TrackerCheckpoint checkpoint() const;
  // Instead of start(): goes on from `state`, whose reference images and last stage are
  // read with `frame(position)`. InputError when the state does not fit this grid.
  void resume(const TrackerCheckpoint& state, const std::function<cv::Mat(int)>& frame);

  const FacetGrid& grid() const { return grid_; }

 private:
  struct Impl;
  const FacetGrid& grid_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace grainflow::dic
