// Lagrangian tracking on synthetic speckle series with exact truth (dic/synth.h): long
// steady flows (simple shear, a shear band), homogeneous stretches, material leaving the
// image, and the Eulerian mode on the same series. The figures behind each bound are
// printed so the test log reads as an accuracy report.

#include <algorithm>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numeric>

#include "grainflow/dic/correlator.h"
#include "grainflow/dic/facet_grid.h"
#include "grainflow/dic/lagrangian.h"
#include "grainflow/dic/motion.h"
#include "grainflow/dic/speckle_pattern.h"
#include "grainflow/dic/synth.h"

using namespace grainflow::dic;

namespace {

constexpr int kWidth = 256, kHeight = 224;

const SpecklePattern& pattern() {
  static const SpecklePattern p([] {
    SpeckleParams s;
    s.width = kWidth;
    s.height = kHeight;
    s.radius_min = 1.5;
    s.radius_max = 3.0;
    s.margin = 160;  // material flows in from beyond the image
    s.seed = 5;
    return s;
  }());
  return p;
}

// `noise`: additive Gaussian noise as a share of the range, drawn anew for every frame.
cv::Mat frame(const Motion& motion, int n, double noise = 0) {
  CameraParams camera;
  camera.width = kWidth;
  camera.height = kHeight;
  camera.bit_depth = 16;
  camera.noise_sigma = noise;
  cv::Mat out;
  render_frame(pattern(), motion, n, camera).convertTo(out, CV_32F);
  return out;
}

FacetGrid make_grid(int facet, int step) {
  FacetGridParams p;
  p.facet_width = p.facet_height = facet;
  p.step_x = p.step_y = step;
  return FacetGrid(cv::Size(kWidth, kHeight), p);
}

const FacetGrid& grid() {
  static const FacetGrid g = make_grid(21, 10);
  return g;
}

// Smaller facets for the shear band: a first-order shape function fitted to a curved
// displacement profile misplaces the facet centre by about u'' w^2 / 24 (w the facet
// size), so the band must be wide against the facet for the 0.5 % bound to be reachable.
const FacetGrid& small_grid() {
  static const FacetGrid g = make_grid(13, 8);
  return g;
}

CorrelationParams correlation() {
  CorrelationParams c;
  c.search_margin = 12;
  c.validation.min_zncc = 0.8;
  return c;
}

PhysicalParams physical() {
  PhysicalParams p;
  p.fps = 1000;
  p.metres_per_px = 1e-4;
  return p;
}

struct Run {
  std::vector<TrackedStage> stages;
};

Run track(const MotionParams& motion_params, int frames, const TrackingParams& tracking = {},
          const std::function<void(const TrackedStage&)>& each = {},
          const FacetGrid& facets = grid()) {
  const Motion motion(motion_params);
  LagrangianTracker tracker(facets, correlation(), tracking, physical(), StrainParams{});
  Run run;
  run.stages.push_back(tracker.start(frame(motion, 0), 0));
  for (int n = 1; n < frames; ++n) {
    run.stages.push_back(tracker.track(frame(motion, n), n));
    if (each)
      each(run.stages.back());
  }
  return run;
}

struct DisplacementErrors {
  std::size_t valid = 0, within = 0;
  double worst_excess = -1e9;  // largest |error| - (0.05 + 0.005 |truth|) [px]
  double rms = 0;
};

// Accumulated displacement of the valid facets against the truth: |error| within
// 0.05 px + 0.5 % of the true displacement.
DisplacementErrors displacement_errors(const TrackedStage& s, const Motion& motion,
                                       const FacetGrid& facets = grid()) {
  DisplacementErrors e;
  double sum_sq = 0;
  for (std::size_t i = 0; i < s.status.size(); ++i) {
    if (s.status[i] != FacetStatus::valid)
      continue;
    const auto truth = motion.displacement(facets.centre_x(i), facets.centre_y(i), s.stage);
    const double error = std::hypot(s.ux[i] - truth[0], s.uy[i] - truth[1]);
    const double bound = 0.05 + 0.005 * std::hypot(truth[0], truth[1]);
    ++e.valid;
    e.within += error <= bound ? 1 : 0;
    e.worst_excess = std::max(e.worst_excess, error - bound);
    sum_sq += error * error;
  }
  e.rms = e.valid > 0 ? std::sqrt(sum_sq / static_cast<double>(e.valid)) : 0.0;
  return e;
}

int stages_with_updates(const Run& run) {
  return static_cast<int>(
      std::count_if(run.stages.begin(), run.stages.end(),
                    [](const TrackedStage& s) { return s.reference_updates > 0; }));
}

}  // namespace

TEST_CASE("200 frames of steady simple shear: accumulated displacement to 0.05 px + 0.5 %",
          "[lagrangian]") {
  MotionParams mp;
  mp.type = MotionParams::Type::affine;
  mp.centre_x = 0.5 * (kWidth - 1);
  mp.centre_y = 0.5 * (kHeight - 1);
  mp.dudy = 0.0015;  // a shear of 0.3 after 200 frames
  const Motion motion(mp);
  const Run run = track(mp, 200);
  const TrackedStage& last = run.stages.back();
  const DisplacementErrors e = displacement_errors(last, motion);
  std::printf(
      "simple shear: %zu valid of %zu active at frame 199, %zu lost; rms %.4f px, worst "
      "excess over the bound %.4f px; reference updated at %d stages\n",
      e.valid, grid().active_count(), last.count(FacetStatus::lost), e.rms, e.worst_excess,
      stages_with_updates(run));
  CHECK(e.valid > grid().active_count() / 2);
  CHECK(e.within == e.valid);
  // The distortion limit (0.1) is passed near a shear of 0.2: the references moved, and
  // the record says to which stage.
  CHECK(stages_with_updates(run) > 0);
  const auto newest = *std::max_element(last.reference_stage.begin(), last.reference_stage.end());
  CHECK(newest > 100);
  // Green-Lagrange strain of a simple shear gamma: Exy = gamma / 2, Eyy = gamma^2 / 2.
  const double gamma = 0.0015 * 199;
  double exy = 0, eyy = 0;
  std::size_t count = 0;
  for (std::size_t i = 0; i < last.status.size(); ++i) {
    if (last.status[i] != FacetStatus::valid || std::isnan(last.exy[i]))
      continue;
    exy += last.exy[i];
    eyy += last.eyy[i];
    ++count;
  }
  REQUIRE(count > 0);
  CHECK(exy / static_cast<double>(count) == Approx(0.5 * gamma).epsilon(0.02));
  CHECK(eyy / static_cast<double>(count) == Approx(0.5 * gamma * gamma).epsilon(0.05));
}

TEST_CASE("200 frames of a shear band: valid facets keep the accumulated displacement",
          "[lagrangian]") {
  MotionParams mp;
  mp.type = MotionParams::Type::shear_band;
  mp.centre_x = 0.5 * (kWidth - 1);
  mp.plug_velocity = 0.12;  // the plug moves 24 px down
  mp.plug_width = 96;
  mp.band_width = 90;  // 10-90 % rise of the velocity across each band
  const Motion motion(mp);
  const Run run = track(mp, 200, {}, {}, small_grid());
  const TrackedStage& last = run.stages.back();
  const DisplacementErrors e = displacement_errors(last, motion, small_grid());
  std::size_t plug = 0;
  for (std::size_t i = 0; i < last.status.size(); ++i) {
    if (last.status[i] == FacetStatus::valid &&
        std::abs(small_grid().centre_x(i) - mp.centre_x) < 20)
      ++plug;
  }
  std::printf(
      "shear band: %zu valid (%zu in the plug), %zu recovered, %zu lost; rms %.4f px, "
      "worst excess %.4f px; reference updated at %d stages\n",
      e.valid, plug, last.count(FacetStatus::recovered), last.count(FacetStatus::lost), e.rms,
      e.worst_excess, stages_with_updates(run));
  CHECK(plug > 10);
  CHECK(e.within == e.valid);
  CHECK(stages_with_updates(run) > 0);
}

TEST_CASE("a sharp shear band: a recovered facet is right, or the facet stays lost",
          "[lagrangian]") {
  // A plug at 4 px per frame between static zones with bands 6 px wide (10-90 %): the
  // facets on a band lose their match, and their neighbours lie on both sides of it. A
  // plane through those put the facet anywhere between the plug and the rest (errors of
  // many px, flagged recovered); the fit's residual now says so and it stays lost.
  MotionParams mp;
  mp.type = MotionParams::Type::shear_band;
  mp.centre_x = 0.5 * (kWidth - 1);
  mp.plug_velocity = 4.0;  // px per frame
  mp.plug_width = 64;
  mp.band_width = 6;
  const Motion motion(mp);
  double worst = 0, sum_sq = 0;
  std::size_t recovered = 0;
  const Run run = track(mp, 12, {}, [&](const TrackedStage& s) {
    for (std::size_t i = 0; i < s.status.size(); ++i) {
      if (s.status[i] != FacetStatus::recovered)
        continue;
      const auto truth = motion.displacement(grid().centre_x(i), grid().centre_y(i), s.stage);
      const double error = std::hypot(s.ux[i] - truth[0], s.uy[i] - truth[1]);
      worst = std::max(worst, error);
      sum_sq += error * error;
      ++recovered;
    }
  });
  const double rms = recovered ? std::sqrt(sum_sq / static_cast<double>(recovered)) : 0.0;
  std::printf(
      "sharp shear band: %zu recovered facet-stages, rms %.4f px, worst %.4f px; "
      "%zu lost at the end\n",
      recovered, rms, worst, run.stages.back().count(FacetStatus::lost));
  CHECK(run.stages.back().count(FacetStatus::lost) > 0);  // the band's facets are lost
  CHECK(rms <= 0.1);
}

TEST_CASE("a sharp shear band with the split-facet test: no valid facet off by 0.5 px",
          "[lagrangian]") {
  // The series above. Without the test the facets on a band edge are tracked on with a
  // warp that fits neither side; with it they are flagged discontinuity and lost.
  MotionParams mp;
  mp.type = MotionParams::Type::shear_band;
  mp.centre_x = 0.5 * (kWidth - 1);
  mp.plug_velocity = 4.0;
  mp.plug_width = 64;
  mp.band_width = 6;
  const Motion motion(mp);
  struct Tally {
    std::size_t valid = 0, flagged = 0, above = 0;
    double worst = 0;
  };
  const auto run = [&](double split_limit) {
    CorrelationParams c = correlation();
    c.validation.split_limit = split_limit;
    LagrangianTracker tracker(grid(), c, {}, physical(), StrainParams{});
    tracker.start(frame(motion, 0), 0);
    Tally t;
    for (int n = 1; n < 12; ++n) {
      const TrackedStage s = tracker.track(frame(motion, n), n);
      t.flagged += s.count(FacetStatus::discontinuity);
      for (std::size_t i = 0; i < s.size(); ++i) {
        if (s.status[i] != FacetStatus::valid)
          continue;
        const auto truth = motion.displacement(grid().centre_x(i), grid().centre_y(i), n);
        const double error = std::hypot(s.ux[i] - truth[0], s.uy[i] - truth[1]);
        ++t.valid;
        t.above += error > 0.5 ? 1 : 0;
        t.worst = std::max(t.worst, error);
      }
    }
    std::printf(
        "sharp shear band, split_limit %.2f: %zu valid facet-stages (%zu off by more than "
        "0.5 px, worst %.3f px), %zu flagged discontinuity\n",
        split_limit, t.valid, t.above, t.worst, t.flagged);
    return t;
  };
  const Tally before = run(0);
  const Tally after = run(0.02);
  CHECK(before.flagged == 0);
  CHECK(after.flagged > 0);
  CHECK(after.above == 0);
  CHECK(after.worst <= 0.5);
  CHECK(after.valid > before.valid / 2);  // the test flags the band, not the field
}

TEST_CASE("tracked facets' uncertainty covers their true error on a noisy translation",
          "[lagrangian]") {
  // 0.3 px per frame in x and 0.2 in y with 1 % noise, a reference update every 6 stages:
  // the accumulated displacement's sigma adds the periods in quadrature. For a Gaussian
  // error 95.4 % lie within +-2 sigma. The velocity (the chord between two stages) has its
  // own sigma: the two stages' sigma since the reference in quadrature, or this stage's
  // alone where the chord starts at its reference image (stages 1, 7 and 13 here).
  MotionParams mp;
  mp.ux = 0.3;
  mp.uy = 0.2;
  const Motion motion(mp);
  TrackingParams tracking;
  tracking.update_every = 6;
  LagrangianTracker tracker(grid(), correlation(), tracking, physical(), StrainParams{});
  TrackedStage before = tracker.start(frame(motion, 0, 0.01), 0);
  // The exact velocity [m/s]: px per frame times metres per px times frames per second.
  const double to_velocity = physical().metres_per_px * physical().fps;
  const double true_vx = mp.ux * to_velocity, true_vy = mp.uy * to_velocity;
  std::size_t samples = 0, within = 0, reference_samples = 0, first_within = 0;
  // The velocity's tallies: [0] within a reference period, [1] after a reference update.
  std::size_t velocity_samples[2] = {}, velocity_within[2] = {};
  double velocity_sigma[2] = {}, velocity_error[2] = {};
  double sigma_sum = 0, sigma_first = 0;
  for (int n = 1; n <= 13; ++n) {
    const TrackedStage s = tracker.track(frame(motion, n, 0.01), n);
    double stage_sigma = 0;
    std::size_t stage_count = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (std::isnan(s.vx[i])) {
        CHECK(std::isnan(s.sigma_vx[i]));
        CHECK(std::isnan(s.sigma_vy[i]));
      }
      if (s.status[i] != FacetStatus::valid) {
        CHECK(std::isnan(s.sigma_ux[i]));
        continue;
      }
      if (n <= 12) {
        const auto truth = motion.displacement(grid().centre_x(i), grid().centre_y(i), n);
        REQUIRE(s.sigma_ux[i] > 0);
        REQUIRE(s.sigma_uy[i] > 0);
        within += std::abs(s.ux[i] - truth[0]) <= 2 * s.sigma_ux[i] ? 1 : 0;
        within += std::abs(s.uy[i] - truth[1]) <= 2 * s.sigma_uy[i] ? 1 : 0;
        samples += 2;
        stage_sigma += s.sigma_ux[i];
        ++stage_count;
        // In the first period the displacement is the one measured against stage 0.
        if (n < 6) {
          CHECK(s.sigma_ux[i] == Approx(s.sigma_ux_reference[i]).epsilon(1e-12));
          first_within += std::abs(s.ux[i] - truth[0]) <= 2 * s.sigma_ux[i] ? 1 : 0;
          first_within += std::abs(s.uy[i] - truth[1]) <= 2 * s.sigma_uy[i] ? 1 : 0;
          reference_samples += 2;
        }
      }
      if (std::isnan(s.vx[i]))
        continue;
      REQUIRE(s.sigma_vx[i] > 0);
      REQUIRE(s.sigma_vy[i] > 0);
      const bool moved = before.reference_stage[i] == before.stage;
      const int b = moved ? 1 : 0;
      velocity_within[b] += std::abs(s.vx[i] - true_vx) <= 2 * s.sigma_vx[i] ? 1 : 0;
      velocity_within[b] += std::abs(s.vy[i] - true_vy) <= 2 * s.sigma_vy[i] ? 1 : 0;
      velocity_samples[b] += 2;
      velocity_sigma[b] += s.sigma_vx[i] * s.sigma_vx[i] + s.sigma_vy[i] * s.sigma_vy[i];
      velocity_error[b] +=
          (s.vx[i] - true_vx) * (s.vx[i] - true_vx) + (s.vy[i] - true_vy) * (s.vy[i] - true_vy);
      // The rule, from the two stages' own sigma since the reference.
      const double expected =
          moved ? s.sigma_ux_reference[i]
                : std::hypot(s.sigma_ux_reference[i], before.sigma_ux_reference[i]);
      CHECK(s.sigma_vx[i] == Approx(expected * to_velocity).epsilon(1e-12));
    }
    if (n <= 12) {
      REQUIRE(stage_count > 0);
      if (n == 1)
        sigma_first = stage_sigma / static_cast<double>(stage_count);
      if (n == 12)
        sigma_sum = stage_sigma / static_cast<double>(stage_count);
    }
    before = s;
  }
  const double share = static_cast<double>(within) / static_cast<double>(samples);
  const auto ratio = [](double a, double b) { return a / b; };
  const auto rms = [](double sum, std::size_t count) {
    return std::sqrt(sum / static_cast<double>(count));
  };
  const std::size_t all_velocity = velocity_samples[0] + velocity_samples[1];
  const double velocity_share = ratio(static_cast<double>(velocity_within[0] + velocity_within[1]),
                                      static_cast<double>(all_velocity));
  const double rms_sigma = rms(velocity_sigma[0] + velocity_sigma[1], all_velocity);
  const double rms_error = rms(velocity_error[0] + velocity_error[1], all_velocity);
  std::printf(
      "noisy translation (1 %%): %zu facet components, %.1f %% within +-2 sigma (%.1f %% in the "
      "first reference period); mean sigma_ux %.4f px at stage 1, %.4f px at stage 12\n",
      samples, 100 * share,
      100 * static_cast<double>(first_within) / static_cast<double>(reference_samples),
      sigma_first, sigma_sum);
  for (int b = 0; b < 2; ++b) {
    std::printf(
        "  velocity %s: %zu components, %.1f %% within +-2 sigma_v; RMS sigma_v %.3g m/s, RMS "
        "error %.3g m/s\n",
        b == 0 ? "within a reference period" : "after a reference update", velocity_samples[b],
        100 * ratio(static_cast<double>(velocity_within[b]),
                    static_cast<double>(velocity_samples[b])),
        rms(velocity_sigma[b], velocity_samples[b]), rms(velocity_error[b], velocity_samples[b]));
  }
  std::printf(
      "  velocity, all: %zu components, %.1f %% within +-2 sigma_v; RMS sigma_v %.3g m/s, RMS "
      "error %.3g m/s\n",
      all_velocity, 100 * velocity_share, rms_sigma, rms_error);
  CHECK(reference_samples > 0);
  CHECK(share >= 0.90);
  CHECK(share <= 0.98);
  // Two reference periods finished by stage 12: about sqrt(2) times a period's sigma.
  CHECK(sigma_sum > 1.25 * sigma_first);
  CHECK(sigma_sum < 1.6 * sigma_first);
  // Both branches of the rule were taken. After a reference update the chord starts at the
  // reference itself and sigma_v is the stage's own: calibrated like the Eulerian pair's.
  // Within a period the two positions share their reference image's noise, which cancels
  // in the chord while the rule adds it twice: sigma_v errs high, by about sqrt(2) when
  // the two images' noise weigh alike.
  CHECK(velocity_samples[1] > 0);
  CHECK(velocity_samples[0] > velocity_samples[1]);
  CHECK(velocity_share >= 0.95);
  CHECK(velocity_share <= 0.995);
  const double after_update =
      static_cast<double>(velocity_within[1]) / static_cast<double>(velocity_samples[1]);
  CHECK(after_update >= 0.92);
  CHECK(after_update <= 0.98);
  const double rms_after = ratio(rms(velocity_sigma[1], velocity_samples[1]),
                                 rms(velocity_error[1], velocity_samples[1]));
  CHECK(rms_after > 0.9);
  CHECK(rms_after < 1.15);
  const double rms_within = ratio(rms(velocity_sigma[0], velocity_samples[0]),
                                  rms(velocity_error[0], velocity_samples[0]));
  CHECK(rms_within > 1.2);
  CHECK(rms_within < 1.6);
}

TEST_CASE("a facet occluded in a smooth flow is recovered from its neighbours", "[lagrangian]") {
  // Simple shear; from frame 4 on a 16 x 16 px patch of the image is a flat grey (dust on
  // the glass): the facets on it lose their match, while their neighbours move as one
  // affine field, which the recovery reproduces within the tracking error.
  MotionParams mp;
  mp.type = MotionParams::Type::affine;
  mp.centre_x = 0.5 * (kWidth - 1);
  mp.centre_y = 0.5 * (kHeight - 1);
  mp.dudy = 0.003;
  const Motion motion(mp);
  LagrangianTracker tracker(grid(), correlation(), TrackingParams{}, physical(), StrainParams{});
  const auto occluded = [&](int n) {
    cv::Mat f = frame(motion, n);
    if (n >= 4)
      f(cv::Rect(120, 100, 16, 16)).setTo(cv::mean(f)[0]);
    return f;
  };
  tracker.start(occluded(0), 0);
  double sum_sq = 0;
  std::size_t recovered = 0;
  for (int n = 1; n < 10; ++n) {
    const TrackedStage s = tracker.track(occluded(n), n);
    for (std::size_t i = 0; i < s.status.size(); ++i) {
      if (s.status[i] != FacetStatus::recovered)
        continue;
      const auto truth = motion.displacement(grid().centre_x(i), grid().centre_y(i), s.stage);
      sum_sq += std::pow(s.ux[i] - truth[0], 2) + std::pow(s.uy[i] - truth[1], 2);
      ++recovered;
    }
  }
  const double rms = recovered ? std::sqrt(sum_sq / static_cast<double>(recovered)) : 0.0;
  std::printf("occluded patch: %zu recovered facet-stages, rms %.4f px\n", recovered, rms);
  CHECK(recovered > 0);
  CHECK(rms < 0.05);
}

TEST_CASE("homogeneous stretch of 1, 5 and 20 % over 50 frames: Green-Lagrange strain to 2 %",
          "[lagrangian]") {
  for (const double strain : {0.01, 0.05, 0.20}) {
    for (const auto source :
         {TrackingParams::StrainSource::fit, TrackingParams::StrainSource::icgn}) {
      MotionParams mp;
      mp.type = MotionParams::Type::affine;
      mp.centre_x = 0.5 * (kWidth - 1);
      mp.centre_y = 0.5 * (kHeight - 1);
      mp.dudx = strain / 49;  // F_xx = 1 + strain at frame 49
      TrackingParams tp;
      tp.strain_source = source;
      const Run run = track(mp, 50, tp);
      const TrackedStage& last = run.stages.back();
      const double truth = strain + 0.5 * strain * strain;  // E_xx = (F_xx^2 - 1) / 2
      double worst = 0, worst_other = 0, sum = 0;
      std::size_t count = 0;
      for (std::size_t i = 0; i < last.status.size(); ++i) {
        if (last.status[i] != FacetStatus::valid || std::isnan(last.exx[i]))
          continue;
        worst = std::max(worst, std::abs(last.exx[i] - truth) / truth);
        worst_other = std::max({worst_other, std::abs(last.eyy[i]), std::abs(last.exy[i])});
        sum += last.exx[i];
        ++count;
      }
      std::printf(
          "stretch %.0f %% (%s): %zu facets, mean Exx %.5f (truth %.5f), worst relative "
          "error %.4f, worst |Eyy|, |Exy| %.5f, engineering xx %.5f\n",
          100 * strain, strain_source_name(source).c_str(), count, sum / static_cast<double>(count),
          truth, worst, worst_other, last.eng_xx[grid().index(grid().nx() / 2, grid().ny() / 2)]);
      REQUIRE(count > 20);
      // The plane fit (the default) holds every facet to 2 %; a single facet's own IC-GN
      // gradient scatters more (about 4e-4 on these 21 px facets), so there the bound
      // holds for the field mean.
      if (source == TrackingParams::StrainSource::fit)
        CHECK(worst < 0.02);
      CHECK(sum / static_cast<double>(count) == Approx(truth).epsilon(0.02));
      CHECK(worst_other < 0.02 * truth);
      // Engineering strain: the stretch of an x fibre minus one, the applied strain itself.
      CHECK(last.eng_xx[grid().index(grid().nx() / 2, grid().ny() / 2)] ==
            Approx(strain).epsilon(0.02));
    }
  }
}

namespace {

// 1.5 px/frame to the right, 0.25 down: material leaves at the right and bottom edges
// and enters at the left and top.
MotionParams drift() {
  MotionParams mp;
  mp.type = MotionParams::Type::translation;
  mp.ux = 1.5;
  mp.uy = 0.25;
  return mp;
}

}  // namespace

TEST_CASE("material that leaves the image: its facets are lost and carry no values",
          "[lagrangian]") {
  const MotionParams mp = drift();
  const Motion motion(mp);
  const Run run = track(mp, 60);
  const TrackedStage& last = run.stages.back();
  std::size_t outside = 0, lost_outside = 0;
  for (std::size_t i = 0; i < last.status.size(); ++i) {
    const auto u = motion.displacement(grid().centre_x(i), grid().centre_y(i), last.stage);
    // The facet rectangle's right edge beyond the last pixel column: not in the image.
    const double right = grid().centre_x(i) + u[0] + 10;
    if (right > kWidth - 1) {
      ++outside;
      lost_outside += last.status[i] == FacetStatus::lost ? 1 : 0;
      CHECK(last.status[i] == FacetStatus::lost);
      CHECK(std::isnan(last.ux[i]));
      CHECK(std::isnan(last.x[i]));
      CHECK(std::isnan(last.exx[i]));
    }
  }
  const DisplacementErrors e = displacement_errors(last, motion);
  std::printf(
      "leaving the image: %zu of %zu facets carried out, %zu of them lost; %zu valid, "
      "rms %.4f px\n",
      outside, grid().active_count(), lost_outside, e.valid, e.rms);
  CHECK(outside > 0);
  CHECK(e.within == e.valid);
  // The lost ones never come back: once lost, lost (or recovered inside the image).
  for (std::size_t k = 1; k < run.stages.size(); ++k) {
    for (std::size_t i = 0; i < last.status.size(); ++i) {
      if (run.stages[k - 1].status[i] == FacetStatus::lost)
        CHECK(run.stages[k].status[i] != FacetStatus::valid);
    }
  }
}

TEST_CASE("Lagrangian and Eulerian velocities agree on the same series", "[lagrangian]") {
  MotionParams mp;
  mp.type = MotionParams::Type::affine;
  mp.centre_x = 0.5 * (kWidth - 1);
  mp.centre_y = 0.5 * (kHeight - 1);
  mp.dudy = 0.01;  // steady simple shear
  mp.dvdx = 0.004;
  const Motion motion(mp);
  const PairCorrelator eulerian(grid(), correlation());
  const double px_per_frame = 1.0 / (physical().metres_per_px * physical().fps);
  double worst = 0;
  std::size_t compared = 0;
  cv::Mat previous = frame(motion, 0);
  track(mp, 12, {}, [&](const TrackedStage& s) {
    const cv::Mat current = frame(motion, s.stage);
    const Field field = eulerian.correlate(previous, current);
    previous = current;
    // The Eulerian displacement field of the pair (facets on the fixed grid of the first
    // frame), bilinear between facet centres, at the Lagrangian facets' positions in the
    // first frame.
    for (std::size_t i = 0; i < s.status.size(); ++i) {
      if (std::isnan(s.vx[i]))
        continue;
      const double vx = s.vx[i] * px_per_frame, vy = s.vy[i] * px_per_frame;
      const double mx = s.x[i] - vx, my = s.y[i] - vy;
      const double gx = (mx - grid().x(0)) / 10, gy = (my - grid().y(0)) / 10;
      const int ix = static_cast<int>(std::floor(gx)), iy = static_cast<int>(std::floor(gy));
      if (ix < 0 || iy < 0 || ix + 1 >= grid().nx() || iy + 1 >= grid().ny())
        continue;
      const double tx = gx - ix, ty = gy - iy;
      double u = 0, v = 0;
      bool usable = true;
      for (int dy = 0; dy < 2; ++dy) {
        for (int dx = 0; dx < 2; ++dx) {
          const std::size_t j = grid().index(ix + dx, iy + dy);
          usable = usable && field.usable(j);
          const double w = (dx ? tx : 1 - tx) * (dy ? ty : 1 - ty);
          u += w * field.u[j];
          v += w * field.v[j];
        }
      }
      if (!usable)
        continue;
      worst = std::max(worst, std::hypot(u - vx, v - vy));
      ++compared;
    }
  });
  std::printf(
      "Lagrangian vs Eulerian: %zu facet-stages compared, largest difference %.4f "
      "px/frame\n",
      compared, worst);
  REQUIRE(compared > 1000);
  CHECK(worst < 0.02);
}

TEST_CASE("field-scope updates move every reference together", "[lagrangian]") {
  MotionParams mp;
  mp.type = MotionParams::Type::translation;
  mp.ux = 0.3;
  mp.uy = -0.2;
  TrackingParams tp;
  tp.scope = TrackingParams::Scope::field;
  tp.update_every = 5;
  const Run run = track(mp, 16, tp);
  for (const auto& s : run.stages) {
    if (s.stage > 0 && s.stage % 5 == 0)
      CHECK(s.reference_updates == static_cast<int>(s.count(FacetStatus::valid)));
    else
      CHECK(s.reference_updates == 0);
  }
  const TrackedStage& last = run.stages.back();
  for (std::size_t i = 0; i < last.status.size(); ++i) {
    if (last.status[i] == FacetStatus::valid)
      CHECK(last.reference_stage[i] == 15);
  }
  const DisplacementErrors e = displacement_errors(last, Motion(mp));
  CHECK(e.within == e.valid);
}

TEST_CASE("tracking gives bit-identical fields for 1 and 2 threads", "[lagrangian]") {
  MotionParams mp;
  mp.type = MotionParams::Type::shear_band;
  mp.centre_x = 0.5 * (kWidth - 1);
  mp.plug_velocity = 0.6;
  mp.plug_width = 96;
  mp.band_width = 40;
  std::vector<Run> runs;
  for (int threads : {1, 2}) {
    set_facet_threads(threads);
    TrackingParams tp;
    tp.update_strain = 0.02;  // many reference updates, the paths that differ most
    runs.push_back(track(mp, 16, tp));
  }
  set_facet_threads(0);
  int updates = 0;
  for (std::size_t k = 0; k < runs[0].stages.size(); ++k) {
    const TrackedStage &a = runs[0].stages[k], &b = runs[1].stages[k];
    CHECK(a.status == b.status);
    CHECK(a.reference_stage == b.reference_stage);
    CHECK(a.reference_updates == b.reference_updates);
    updates += a.reference_updates;
    // Bitwise: NaN where undefined in both, the same bits everywhere else.
    for (const auto member : {&TrackedStage::x, &TrackedStage::ux, &TrackedStage::fxy,
                              &TrackedStage::exy, &TrackedStage::vx, &TrackedStage::vorticity}) {
      const auto &va = a.*member, &vb = b.*member;
      REQUIRE(va.size() == vb.size());
      std::size_t differ = 0;
      for (std::size_t i = 0; i < va.size(); ++i) {
        const bool same = std::isnan(va[i]) ? std::isnan(vb[i]) : va[i] == vb[i];
        differ += same ? 0 : 1;
      }
      CHECK(differ == 0);
    }
  }
  CHECK(updates > 0);
}

namespace {

// Chebyshev distance in grid steps from site i of `facets` to the nearest tracked or
// recovered material point of any generation at that stage.
double nearest_material(const TrackedStage& s, const FacetGrid& facets, std::size_t site) {
  double best = 1e9;
  const auto visit = [&](const TrackedField& f) {
    for (std::size_t i = 0; i < f.size(); ++i) {
      if (f.status[i] != FacetStatus::valid && f.status[i] != FacetStatus::recovered)
        continue;
      const double dx = std::abs(f.x[i] - facets.centre_x(site)) / facets.params().step_x;
      const double dy = std::abs(f.y[i] - facets.centre_y(site)) / facets.params().step_y;
      best = std::min(best, std::max(dx, dy));
    }
  };
  visit(s);
  for (const TrackedField& g : s.generations)
    visit(g);
  return best;
}

}  // namespace

TEST_CASE("seeding: material entering the image gets new facets that track it", "[lagrangian]") {
  const MotionParams mp = drift();
  const Motion motion(mp);
  TrackingParams seeding;
  seeding.seed = true;
  seeding.seed_every = 5;
  seeding.seed_min_facets = 3;
  const Run run = track(mp, 60, seeding);
  const Run plain = track(mp, 60);
  const TrackedStage& last = run.stages.back();

  // Coverage: every active site of the grid has tracked material within a step and a half
  // (seeding brings it back below one step every five stages); without seeding the strip
  // the material has vacated (about 88 px) has none.
  std::size_t covered = 0, covered_plain = 0;
  for (std::size_t site = 0; site < grid().size(); ++site) {
    covered += nearest_material(last, grid(), site) <= 1.5 ? 1 : 0;
    covered_plain += nearest_material(plain.stages.back(), grid(), site) <= 1.5 ? 1 : 0;
  }
  const double share = static_cast<double>(covered) / static_cast<double>(grid().size());
  const double share_plain =
      static_cast<double>(covered_plain) / static_cast<double>(grid().size());

  // Seeded facets track their material from the stage they were seeded at.
  std::size_t seeded_valid = 0, within = 0, seeded_total = 0;
  double sum_sq = 0;
  int generations_seen = 0;
  std::size_t slots = 0;  // facets of the generations' rectangles, seeded or not
  for (const TrackedStage& s : run.stages) {
    seeded_total += static_cast<std::size_t>(s.seeded_facets);
    for (const TrackedField& g : s.generations) {
      if (g.seeded == s.stage)
        slots += g.size();
    }
    generations_seen =
        std::max(generations_seen, s.generations.empty() ? 0 : s.generations.back().generation);
  }
  for (const TrackedField& g : last.generations) {
    CHECK(g.seeded > 0);
    CHECK(g.size() == static_cast<std::size_t>(g.nx * g.ny));
    for (std::size_t i = 0; i < g.size(); ++i) {
      if (g.status[i] != FacetStatus::valid)
        continue;
      const auto at_seeding = motion.inverse(g.x0[i], g.y0[i], g.seeded);
      const auto now = motion.displacement(at_seeding[0], at_seeding[1], last.stage);
      const double tx = at_seeding[0] + now[0] - g.x0[i], ty = at_seeding[1] + now[1] - g.y0[i];
      const double error = std::hypot(g.ux[i] - tx, g.uy[i] - ty);
      ++seeded_valid;
      within += error <= 0.05 + 0.005 * std::hypot(tx, ty) ? 1 : 0;
      sum_sq += error * error;
    }
  }
  std::printf(
      "seeding: %zu facets seeded in %d generations of %zu slots (%zu generations still "
      "tracked at the end, %zu valid seeded facets, rms %.4f px); sites with material "
      "within 1.5 steps: %.1f %% (%.1f %% without seeding)\n",
      seeded_total, generations_seen, slots, last.generations.size(), seeded_valid,
      seeded_valid > 0 ? std::sqrt(sum_sq / static_cast<double>(seeded_valid)) : 0.0, 100 * share,
      100 * share_plain);
  CHECK(generations_seen >= 5);
  // Material entering along two edges is stored as bands, not as whole-grid rectangles.
  CHECK(slots <= 2 * seeded_total);
  CHECK(seeded_valid > 50);
  CHECK(within == seeded_valid);
  CHECK(share >= 0.97);
  CHECK(share_plain < 0.75);
  // The first grid itself is tracked as without seeding.
  for (std::size_t i = 0; i < last.size(); ++i)
    CHECK(last.status[i] == plain.stages.back().status[i]);
  // A generation starts from its sites: no displacement and no velocity at the stage it
  // was seeded at.
  for (std::size_t k = 1; k < run.stages.size(); ++k) {
    for (const TrackedField& g : run.stages[k].generations) {
      if (g.seeded != run.stages[k].stage)
        continue;
      for (std::size_t i = 0; i < g.size(); ++i) {
        if (g.status[i] == FacetStatus::masked)
          continue;
        CHECK(std::isnan(g.vx[i]));  // no velocity at the stage it was seeded
        CHECK(g.ux[i] == 0.0);
      }
    }
  }
}
