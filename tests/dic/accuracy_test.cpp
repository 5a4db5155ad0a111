// Accuracy of the facet pipeline on synthetic speckle series with exact truth (dic/synth.h):
// 512x512 images, speckle radius 2-4 px, 32x32 facets at step 16, the bounds of the
// project's accuracy requirements. The bias and random error per shift are printed so the
// peak-locking curve of the Gaussian fit can be read from the test log.

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <functional>

#include "grainflow/dic/correlator.h"
#include "grainflow/dic/facet_grid.h"
#include "grainflow/dic/motion.h"
#include "grainflow/dic/speckle_pattern.h"
#include "grainflow/dic/synth.h"

using namespace grainflow::dic;

namespace {

constexpr int kSize = 512;

const SpecklePattern& pattern() {
  static const SpecklePattern p([] {
    SpeckleParams s;
    s.width = s.height = kSize;
    s.radius_min = 2.0;
    s.radius_max = 4.0;
    s.seed = 11;
    return s;
  }());
  return p;
}

cv::Mat frame(const MotionParams& motion, int n, double noise = 0.0) {
  CameraParams camera;
  camera.width = camera.height = kSize;
  camera.noise_sigma = noise;
  cv::Mat image = render_frame(pattern(), Motion(motion), n, camera);
  cv::Mat out;
  image.convertTo(out, CV_32F);
  return out;
}

const FacetGrid& grid() {
  static const FacetGrid g(cv::Size(kSize, kSize), FacetGridParams{});
  return g;
}

struct Errors {
  double bias_u = 0, bias_v = 0, std_u = 0, std_v = 0, rmse = 0;
  double grad_rms = 0;  // RMS error of the four gradients
  std::size_t valid = 0;
};

// Errors of the usable facets of `field` against the motion's truth between frames a, b.
Errors errors(const Field& field, const Motion& motion, int a, int b,
              const std::function<bool(double, double)>& include = {}) {
  Errors e;
  std::vector<double> du, dv, dg;
  for (std::size_t i = 0; i < field.size(); ++i) {
    if (!field.usable(i))
      continue;
    const double x = grid().centre_x(i), y = grid().centre_y(i);
    if (include && !include(x, y))
      continue;
    // The facet centre is a point of frame a; its material point in frame 0:
    const auto X = motion.inverse(x, y, a);
    const auto ua = motion.displacement(X[0], X[1], a);
    const auto ub = motion.displacement(X[0], X[1], b);
    du.push_back(field.u[i] - (ub[0] - ua[0]));
    dv.push_back(field.v[i] - (ub[1] - ua[1]));
    if (a == 0) {
      const auto g = motion.gradient(X[0], X[1], b);
      dg.push_back(field.dudx[i] - g[0]);
      dg.push_back(field.dudy[i] - g[1]);
      dg.push_back(field.dvdx[i] - g[2]);
      dg.push_back(field.dvdy[i] - g[3]);
    }
  }
  e.valid = du.size();
  if (du.empty())
    return e;
  auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v)
      s += x;
    return s / static_cast<double>(v.size());
  };
  auto stdev = [&](const std::vector<double>& v) {
    const double m = mean(v);
    double s = 0;
    for (double x : v)
      s += (x - m) * (x - m);
    return std::sqrt(s / static_cast<double>(v.size()));
  };
  e.bias_u = mean(du);
  e.bias_v = mean(dv);
  e.std_u = stdev(du);
  e.std_v = stdev(dv);
  double sq = 0;
  for (std::size_t k = 0; k < du.size(); ++k)
    sq += du[k] * du[k] + dv[k] * dv[k];
  e.rmse = std::sqrt(sq / static_cast<double>(du.size()));
  double gq = 0;
  for (double g : dg)
    gq += g * g;
  e.grad_rms = dg.empty() ? 0 : std::sqrt(gq / static_cast<double>(dg.size()));
  return e;
}

// Facets whose footprint the motion keeps inside the image (between the outer pixel
// centres) from frame a to b: the ones that can be matched over their whole area.
std::size_t trackable(const Motion& motion, int a, int b) {
  std::size_t count = 0;
  for (std::size_t i = 0; i < grid().size(); ++i) {
    bool inside = true;
    for (double dx : {-15.5, 15.5}) {
      for (double dy : {-15.5, 15.5}) {
        const double x = grid().centre_x(i) + dx, y = grid().centre_y(i) + dy;
        const auto X = motion.inverse(x, y, a);
        const auto ua = motion.displacement(X[0], X[1], a);
        const auto ub = motion.displacement(X[0], X[1], b);
        const double xb = x + ub[0] - ua[0], yb = y + ub[1] - ua[1];
        inside = inside && xb >= 0 && yb >= 0 && xb <= kSize - 1 && yb <= kSize - 1;
      }
    }
    count += inside ? 1 : 0;
  }
  return count;
}

MotionParams translation(double ux, double uy) {
  MotionParams m;
  m.type = MotionParams::Type::translation;
  m.ux = ux;
  m.uy = uy;
  return m;
}

Field run(const cv::Mat& a, const cv::Mat& b, const CorrelationParams& params) {
  return PairCorrelator(grid(), params).correlate(a, b);
}

CorrelationParams gaussian_only() {
  CorrelationParams p;
  p.refinement = Refinement::none;
  return p;
}

}  // namespace

TEST_CASE("subpixel translations: IC-GN removes peak locking", "[accuracy]") {
  const cv::Mat reference = frame(translation(0, 0), 0);
  std::printf("\n  axis  shift   gauss bias  gauss std   icgn bias   icgn std  [px]\n");
  for (char axis : {'x', 'y'}) {
    for (int k = 0; k <= 10; ++k) {
      const double s = 0.1 * k;
      const MotionParams m = axis == 'x' ? translation(s, 0) : translation(0, s);
      const cv::Mat target = frame(m, 1);
      const Motion motion(m);
      const Errors g = errors(run(reference, target, gaussian_only()), motion, 0, 1);
      const Field refined = run(reference, target, CorrelationParams{});
      const Errors r = errors(refined, motion, 0, 1);
      const double gb = axis == 'x' ? g.bias_u : g.bias_v, gs = axis == 'x' ? g.std_u : g.std_v;
      const double rb = axis == 'x' ? r.bias_u : r.bias_v, rs = axis == 'x' ? r.std_u : r.std_v;
      std::printf("  %c     %.1f   %+9.5f  %9.5f   %+9.6f  %9.6f\n", axis, s, gb, gs, rb, rs);
      INFO("axis " << axis << " shift " << s);
      CHECK(r.valid >= trackable(motion, 0, 1));
      CHECK(std::abs(rb) <= 0.002);
      CHECK(rs <= 0.003);
      // The other component stays at zero too.
      CHECK(std::abs(axis == 'x' ? r.bias_v : r.bias_u) <= 0.002);
      CHECK(std::abs(gb) <= 0.05);
    }
  }
}

TEST_CASE("2 % noise: IC-GN random error stays below 0.02 px", "[accuracy]") {
  const cv::Mat reference = frame(translation(0, 0), 0, 0.02);
  for (double s : {0.0, 0.3, 0.5, 0.8}) {
    const MotionParams m = translation(s, 0.5 * s);
    const Errors r =
        errors(run(reference, frame(m, 1, 0.02), CorrelationParams{}), Motion(m), 0, 1);
    std::printf("  noise 2%%  shift (%.2f, %.2f): bias (%+.5f, %+.5f) std (%.5f, %.5f) px\n", s,
                0.5 * s, r.bias_u, r.bias_v, r.std_u, r.std_v);
    INFO("shift " << s);
    CHECK(r.valid >= trackable(Motion(m), 0, 1) * 99 / 100);
    CHECK(r.std_u <= 0.02);
    CHECK(r.std_v <= 0.02);
    CHECK(std::abs(r.bias_u) <= 0.005);
    CHECK(std::abs(r.bias_v) <= 0.005);
  }
}

TEST_CASE("large translations are found by the search margin and by coarse-to-fine", "[accuracy]") {
  const cv::Mat reference = frame(translation(0, 0), 0);
  CorrelationParams coarse_to_fine;
  coarse_to_fine.coarse_facets = {64};
  coarse_to_fine.search_margin = 16;
  coarse_to_fine.pass_margin = 3;
  for (const auto& shift :
       {cv::Point2d(3.3, -3.3), cv::Point2d(12.7, 3.3), cv::Point2d(-12.7, 12.7)}) {
    const MotionParams m = translation(shift.x, shift.y);
    const cv::Mat target = frame(m, 1);
    for (const CorrelationParams& params : {CorrelationParams{}, coarse_to_fine}) {
      const Errors r = errors(run(reference, target, params), Motion(m), 0, 1);
      std::printf("  shift (%.1f, %.1f) %s: bias (%+.6f, %+.6f) std (%.6f, %.6f), %zu valid\n",
                  shift.x, shift.y, params.coarse_facets.empty() ? "margin 16" : "64 -> 32  ",
                  r.bias_u, r.bias_v, r.std_u, r.std_v, r.valid);
      INFO("shift " << shift.x << ", " << shift.y);
      // Facets carried out of the image cannot be matched; every other one must be.
      CHECK(r.valid >= trackable(Motion(m), 0, 1));
      CHECK(std::abs(r.bias_u) <= 0.002);
      CHECK(std::abs(r.bias_v) <= 0.002);
      CHECK(r.std_u <= 0.003);
      CHECK(r.std_v <= 0.003);
    }
  }
}

TEST_CASE("rotation of 2 degrees and a 1 % affine strain", "[accuracy]") {
  MotionParams rotation;
  rotation.type = MotionParams::Type::rotation;
  rotation.angle_deg = 2.0;
  MotionParams affine;
  affine.type = MotionParams::Type::affine;
  affine.dudx = 0.01;
  affine.dudy = 0.004;
  affine.dvdx = -0.003;
  affine.dvdy = -0.01;
  const cv::Mat reference = frame(rotation, 0);
  for (const MotionParams& m : {rotation, affine}) {
    const Motion motion(m);
    const Errors r = errors(run(reference, frame(m, 1), CorrelationParams{}), motion, 0, 1);
    const auto g = motion.gradient(256, 256, 1);
    const double scale = std::max({std::abs(g[0]), std::abs(g[1]), std::abs(g[2]), std::abs(g[3])});
    std::printf("  %s: displacement RMSE %.5f px, gradient RMS error %.2e (%.2f %% of %.4f)\n",
                motion_type_name(m.type).c_str(), r.rmse, r.grad_rms, 100 * r.grad_rms / scale,
                scale);
    INFO(motion_type_name(m.type));
    CHECK(r.valid >= trackable(motion, 0, 1));
    CHECK(r.rmse <= 0.01);
    CHECK(r.grad_rms <= 0.05 * scale);
  }
}

TEST_CASE("shear band: velocity outside the band edges within 0.05 px per frame", "[accuracy]") {
  MotionParams m;
  m.type = MotionParams::Type::shear_band;
  m.plug_velocity = 2.5;
  m.plug_width = 160;
  m.band_width = 12;
  const Motion motion(m);
  const cv::Mat f0 = frame(m, 0), f1 = frame(m, 1), f2 = frame(m, 2);
  const PairCorrelator correlator(grid(), CorrelationParams{});
  const double facet_half = 16;
  auto outside_edges = [&](double x, double) {
    const double distance = std::abs(std::abs(x - m.centre_x) - 0.5 * m.plug_width);
    return distance > m.band_width + facet_half;
  };
  int pair = 0;
  for (const auto& [a, b] : {std::pair{0, 1}, std::pair{1, 2}}) {
    const Field field = correlator.correlate(a == 0 ? f0 : f1, b == 1 ? f1 : f2);
    const Errors all = errors(field, motion, a, b);
    const Errors outside = errors(field, motion, a, b, outside_edges);
    std::printf(
        "  shear band pair %d: velocity RMSE %.4f px/frame over %zu valid facets, "
        "%.4f px/frame outside the band edges\n",
        pair++, all.rmse, all.valid, outside.rmse);
    CHECK(outside.valid > grid().size() / 2);
    CHECK(outside.rmse <= 0.05);
  }
}

// A sharp band (plug 8 px/frame, bands 5 px wide, 32 px facets at step 16): first-order
// facets that straddle an edge come out with errors up to 1.2 px and most of them pass
// every other test; the split-facet test (validation.split_limit) flags them, and leaves
// the facets away from the edges and those of a rigid rotation alone.
TEST_CASE("split-facet test: no facet across a sharp band is reported valid", "[accuracy]") {
  MotionParams m;
  m.type = MotionParams::Type::shear_band;
  m.plug_velocity = 8;
  m.plug_width = 160;
  m.band_width = 5;
  const Motion motion(m);
  CorrelationParams with_split;
  with_split.validation.split_limit = 0.02;
  const PairCorrelator plain(grid(), CorrelationParams{}), split(grid(), with_split);
  // Farther than a facet (plus the band) from either edge: one rigid zone under the facet.
  auto away = [&](double x, double) {
    return std::abs(std::abs(x - m.centre_x) - 0.5 * m.plug_width) > 32 + m.band_width;
  };
  for (const double noise : {0.0, 0.01}) {
    const cv::Mat f0 = frame(m, 0, noise), f1 = frame(m, 1, noise);
    const Field before = plain.correlate(f0, f1);
    const Field after = split.correlate(f0, f1);
    auto worst_valid_error = [&](const Field& field) {
      double worst = 0;
      for (std::size_t i = 0; i < field.size(); ++i) {
        if (!field.usable(i))
          continue;
        const auto X = motion.inverse(grid().centre_x(i), grid().centre_y(i), 0);
        const auto u = motion.displacement(X[0], X[1], 1);
        worst = std::max(worst, std::hypot(field.u[i] - u[0], field.v[i] - u[1]));
      }
      return worst;
    };
    std::size_t flagged = 0, flagged_away = 0;
    for (std::size_t i = 0; i < after.size(); ++i) {
      if (after.status[i] == FacetStatus::discontinuity) {
        ++flagged;
        flagged_away += away(grid().centre_x(i), grid().centre_y(i)) ? 1 : 0;
      }
    }
    const Errors away_errors = errors(after, motion, 0, 1, away);
    std::printf(
        "  sharp band, noise %.2f: worst valid error %.3f px without the split test, %.3f px "
        "with it; %zu facets flagged (%zu away from the edges); RMSE away %.4f px\n",
        noise, worst_valid_error(before), worst_valid_error(after), flagged, flagged_away,
        away_errors.rmse);
    CHECK(worst_valid_error(before) > 0.5);  // the defect the test removes
    CHECK(worst_valid_error(after) <= 0.1);
    CHECK(flagged_away == 0);
    CHECK(away_errors.rmse <= 0.02);
  }
  // A rigid rotation of 2 degrees: smooth, so (almost) nothing to flag.
  MotionParams r;
  r.type = MotionParams::Type::rotation;
  r.angle_deg = 2;
  const Field rotated = split.correlate(frame(r, 0, 0.01), frame(r, 1, 0.01));
  std::size_t flagged = 0, valid = 0;
  for (std::size_t i = 0; i < rotated.size(); ++i) {
    flagged += rotated.status[i] == FacetStatus::discontinuity ? 1 : 0;
    valid += rotated.status[i] == FacetStatus::valid ? 1 : 0;
  }
  std::printf("  rotation 2 deg, 1 %% noise: %zu of %zu facets flagged, %zu valid\n", flagged,
              rotated.size(), valid);
  CHECK(flagged <= 5);
}
