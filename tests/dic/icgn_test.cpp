#include "grainflow/dic/icgn.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <vector>

#include "grainflow/dic/motion.h"
#include "grainflow/dic/speckle_pattern.h"
#include "grainflow/dic/synth.h"

using namespace grainflow::dic;

namespace {

cv::Mat ideal(const SpecklePattern& pattern, const MotionParams& motion, int n) {
  cv::Mat image = render_ideal(pattern, Motion(motion), n, 128, 128);
  cv::Mat out;
  image.convertTo(out, CV_32F, 255.0);
  return out;
}

const SpecklePattern& pattern() {
  static const SpecklePattern p([] {
    SpeckleParams s;
    s.width = s.height = 128;
    s.seed = 21;
    return s;
  }());
  return p;
}

}  // namespace

TEST_CASE("IC-GN converges to a subpixel translation from an integer guess", "[icgn]") {
  MotionParams m;
  m.ux = 0.37;
  m.uy = -0.62;
  const BsplineImage ref(ideal(pattern(), m, 0)), tgt(ideal(pattern(), m, 1));
  const IcgnRefiner refiner(ref, tgt, IcgnParams{});
  const IcgnResult r = refiner.refine(40, 50, 33, 33, {0, 0, 0, -1, 0, 0});
  REQUIRE(r.ok);
  CHECK(r.converged);
  CHECK(r.iterations <= 10);
  CHECK(r.p[0] == Approx(0.37).margin(2e-3));
  CHECK(r.p[3] == Approx(-0.62).margin(2e-3));
  for (int k : {1, 2, 4, 5})
    CHECK(std::abs(r.p[k]) < 1e-3);
  CHECK(r.zncc > 0.999);
}

TEST_CASE("IC-GN measures the facet's deformation (first-order shape function)", "[icgn]") {
  MotionParams m;
  m.type = MotionParams::Type::affine;
  m.centre_x = m.centre_y = 64;
  m.dudx = 0.02;
  m.dudy = -0.01;
  m.dvdx = 0.015;
  m.dvdy = -0.012;
  const BsplineImage ref(ideal(pattern(), m, 0)), tgt(ideal(pattern(), m, 1));
  const IcgnRefiner refiner(ref, tgt, IcgnParams{});
  // Facet centred at (56, 72): 31 x 21 pixels, non-square.
  const IcgnResult r = refiner.refine(41, 62, 31, 21, {0, 0, 0, 0, 0, 0});
  REQUIRE(r.ok);
  CHECK(r.converged);
  const auto truth = Motion(m).displacement(56, 72, 1);
  CHECK(r.p[0] == Approx(truth[0]).margin(3e-3));
  CHECK(r.p[3] == Approx(truth[1]).margin(3e-3));
  CHECK(r.p[1] == Approx(0.02).margin(1e-3));
  CHECK(r.p[2] == Approx(-0.01).margin(1e-3));
  CHECK(r.p[4] == Approx(0.015).margin(1e-3));
  CHECK(r.p[5] == Approx(-0.012).margin(1e-3));
}

TEST_CASE("IC-GN reports failure instead of a number", "[icgn]") {
  MotionParams m;
  m.ux = 0.5;
  const cv::Mat flat(128, 128, CV_32F, cv::Scalar(80));
  const BsplineImage blank(flat), tgt(ideal(pattern(), m, 1));
  const IcgnRefiner no_texture(blank, tgt, IcgnParams{});
  const IcgnResult r = no_texture.refine(40, 40, 21, 21, {0, 0, 0, 0, 0, 0});
  CHECK_FALSE(r.ok);  // singular Hessian

  const BsplineImage ref(ideal(pattern(), m, 0));
  const IcgnRefiner refiner(ref, tgt, IcgnParams{});
  const IcgnResult out = refiner.refine(107, 40, 21, 21, {0.5, 0, 0, 0, 0, 0});
  CHECK_FALSE(out.ok);  // pushed 0.5 px past the right border
  CHECK(out.left_image);

  IcgnParams one;
  one.max_iterations = 1;
  const IcgnResult limited =
      IcgnRefiner(ref, tgt, one).refine(40, 40, 21, 21, {1.4, 0, 0, 0, 0, 0});
  CHECK(limited.iterations == 1);
  CHECK_FALSE(limited.converged);
}

namespace {

// A sinusoidal u(x) = A sin(2 pi (x - 192) / period) on a 384 x 96 speckle image pair.
struct SinePair {
  MotionParams motion;
  cv::Mat reference, target;
};

SinePair sine_pair(double amplitude, double period, double noise_grey_levels = 0) {
  SinePair out;
  out.motion.type = MotionParams::Type::sinusoid;
  out.motion.amplitude = amplitude;
  out.motion.period = period;
  out.motion.centre_x = 192;
  out.motion.centre_y = 48;
  SpeckleParams s;
  s.width = 384;
  s.height = 96;
  s.seed = 5;
  const SpecklePattern speckles(s);
  const Motion motion(out.motion);
  for (int frame : {0, 1}) {
    cv::Mat ideal_image = render_ideal(speckles, motion, frame, 384, 96);
    cv::Mat image;
    ideal_image.convertTo(image, CV_32F, 255.0);
    if (noise_grey_levels > 0) {
      cv::Mat noise(image.size(), CV_32F);
      cv::RNG rng(static_cast<std::uint64_t>(11 + frame));
      rng.fill(noise, cv::RNG::NORMAL, 0.0, noise_grey_levels);
      image += noise;
    }
    (frame == 0 ? out.reference : out.target) = image;
  }
  return out;
}

// Errors of u at the centres of w x w facets along the middle row, every 4 px over two
// periods (or as much of them as the image holds), and the first-order bias u''(x) (w^2 - 1) / 24
// predicted there.
struct SineErrors {
  std::vector<double> error, predicted_bias;
  std::vector<int> order;
  double rms() const {
    double sum = 0;
    for (double e : error)
      sum += e * e;
    return std::sqrt(sum / static_cast<double>(error.size()));
  }
};

SineErrors sine_errors(const SinePair& pair, ShapeFunction shape, int w) {
  IcgnParams params;
  params.shape_function = shape;
  const BsplineImage ref(pair.reference), tgt(pair.target);
  const IcgnRefiner refiner(ref, tgt, params);
  const Motion motion(pair.motion);
  const double k = 2 * M_PI / pair.motion.period;
  SineErrors out;
  const int reach = std::min(static_cast<int>(pair.motion.period), 192 - w);
  for (int cx = 192 - reach; cx < 192 + reach; cx += 4) {
    const double centre_x = cx + 0.5 * (w - 1) - w / 2, centre_y = 48 + 0.5 * (w - 1) - w / 2;
    const auto truth = motion.displacement(centre_x, centre_y, 1);
    const IcgnResult r = refiner.refine(cx - w / 2, 48 - w / 2, w, w, {0, 0, 0, 0, 0, 0});
    REQUIRE(r.ok);
    REQUIRE(r.converged);
    out.error.push_back(r.p[0] - truth[0]);
    out.order.push_back(r.shape_order);
    const double curvature =
        -pair.motion.amplitude * k * k * std::sin(k * (centre_x - pair.motion.centre_x));
    out.predicted_bias.push_back(curvature * (w * w - 1) / 24.0);
  }
  return out;
}

}  // namespace

TEST_CASE("Second-order IC-GN removes the first-order bias u''w^2/24 on a sine", "[icgn]") {
  // 32 px facets on u = 0.5 sin(2 pi x / 96): the first-order bias reaches
  // 0.5 (2 pi / 96)^2 1023 / 24 = 0.091 px.
  const SinePair pair = sine_pair(0.5, 96);
  const SineErrors first = sine_errors(pair, ShapeFunction::first, 32);
  const SineErrors second = sine_errors(pair, ShapeFunction::second, 32);
  // First order: the error is the predicted bias (least squares over the bias slope).
  double num = 0, den = 0, misfit = 0;
  for (std::size_t i = 0; i < first.error.size(); ++i) {
    num += first.error[i] * first.predicted_bias[i];
    den += first.predicted_bias[i] * first.predicted_bias[i];
  }
  const double slope = num / den;
  for (std::size_t i = 0; i < first.error.size(); ++i)
    misfit = std::max(misfit, std::abs(first.error[i] - first.predicted_bias[i]));
  std::printf(
      "\n  sine A 0.5 px, period 96 px, 32 px facets: first-order rms %.4f px, error / "
      "(u'' (w^2-1)/24) = %.3f, worst deviation from the formula %.4f px; second-order "
      "rms %.5f px\n",
      first.rms(), slope, misfit, second.rms());
  CHECK(first.rms() > 0.05);
  // Measured: slope 0.93, worst deviation 0.033 px (IC-GN weights the pixels by their
  // squared gradients, so the bias is the formula's only on average over the pattern).
  CHECK(slope == Approx(0.93).margin(0.06));
  CHECK(misfit < 0.045);
  for (int order : second.order)
    CHECK(order == 2);
  // Measured: 0.0033 px, 18 times below first order.
  CHECK(second.rms() < first.rms() / 10);
  CHECK(second.rms() < 0.005);
}

TEST_CASE("Second-order IC-GN agrees with first order on a translation", "[icgn]") {
  MotionParams m;
  m.ux = 0.37;
  m.uy = -0.62;
  const BsplineImage ref(ideal(pattern(), m, 0)), tgt(ideal(pattern(), m, 1));
  IcgnParams second;
  second.shape_function = ShapeFunction::second;
  const IcgnResult a =
      IcgnRefiner(ref, tgt, IcgnParams{}).refine(40, 50, 33, 33, {0, 0, 0, -1, 0, 0});
  const IcgnResult b = IcgnRefiner(ref, tgt, second).refine(40, 50, 33, 33, {0, 0, 0, -1, 0, 0});
  REQUIRE(a.ok);
  REQUIRE(b.ok);
  CHECK(b.converged);
  CHECK(b.shape_order == 2);
  CHECK(b.p[0] == Approx(a.p[0]).margin(1e-3));
  CHECK(b.p[3] == Approx(a.p[3]).margin(1e-3));
  CHECK(b.p[0] == Approx(0.37).margin(2e-3));
  CHECK(b.p[3] == Approx(-0.62).margin(2e-3));
  for (double c : b.curvature)
    CHECK(std::abs(c) < 1e-4);
  CHECK(b.zncc > 0.999);
}

TEST_CASE("Automatic shape function: second order where the field curves", "[icgn]") {
  // With noise (2 grey levels), the F test keeps first order on a translation and turns to
  // second order at the sine's crests, where u'' is largest.
  const SinePair sine = sine_pair(0.5, 96, 2.0);
  const SineErrors automatic = sine_errors(sine, ShapeFunction::automatic, 32);
  const SineErrors first = sine_errors(sine, ShapeFunction::first, 32);
  int second_at_crests = 0, crests = 0, second_count = 0;
  double largest_bias_kept = 0;
  for (std::size_t i = 0; i < automatic.order.size(); ++i) {
    second_count += automatic.order[i] == 2;
    if (automatic.order[i] == 1)
      largest_bias_kept = std::max(largest_bias_kept, std::abs(automatic.predicted_bias[i]));
    if (std::abs(automatic.predicted_bias[i]) > 0.07) {
      ++crests;
      second_at_crests += automatic.order[i] == 2;
    }
  }
  std::printf(
      "  auto on the sine (2 grey levels noise): %d of %zu facets second order, %d of %d "
      "at the crests; largest first-order bias left %.4f px; rms %.4f px (first order %.4f px, "
      "second %.4f px)\n",
      second_count, automatic.order.size(), second_at_crests, crests, largest_bias_kept,
      automatic.rms(), first.rms(), sine_errors(sine, ShapeFunction::second, 32).rms());
  // Measured: 41 of 48 second order, all 20 crests; largest bias left 0.027 px; rms
  // 0.0107 px against 0.0605 (first) and 0.0093 (second).
  CHECK(second_at_crests == crests);
  CHECK(largest_bias_kept < 0.04);
  CHECK(automatic.rms() < first.rms() / 4);

  const SinePair rest = sine_pair(0.0, 96, 2.0);
  const SineErrors still = sine_errors(rest, ShapeFunction::automatic, 32);
  int still_second = 0;
  for (int order : still.order)
    still_second += order == 2;
  std::printf("  auto at rest (2 grey levels noise): %d of %zu facets second order\n", still_second,
              still.order.size());
  CHECK(still_second <= 1);
}

TEST_CASE("Sine table of docs/validation.md", "[.table]") {
  std::printf(
      "\n| A [px] | period [px] | facet [px] | predicted bias, max [px] | first rms [px] | "
      "first max [px] | second rms [px] | second max [px] | ratio |\n");
  for (const double amplitude : {0.5, 1.0}) {
    for (const double period : {64.0, 96.0, 128.0, 192.0}) {
      const SinePair pair = sine_pair(amplitude, period);
      for (const int w : {21, 32, 41}) {
        const SineErrors first = sine_errors(pair, ShapeFunction::first, w);
        const SineErrors second = sine_errors(pair, ShapeFunction::second, w);
        double first_max = 0, second_max = 0;
        for (std::size_t i = 0; i < first.error.size(); ++i) {
          first_max = std::max(first_max, std::abs(first.error[i]));
          second_max = std::max(second_max, std::abs(second.error[i]));
        }
        const double k = 2 * M_PI / period;
        std::printf("| %.1f | %.0f | %d | %.4f | %.4f | %.4f | %.4f | %.4f | %.0f |\n", amplitude,
                    period, w, amplitude * k * k * (w * w - 1) / 24.0, first.rms(), first_max,
                    second.rms(), second_max, first.rms() / second.rms());
      }
    }
  }
}
