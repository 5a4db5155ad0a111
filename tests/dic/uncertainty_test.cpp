// The per-facet standard uncertainty (uncertainty.h): its parts on inputs with a known
// answer, and its calibration on synthetic speckle series with exact truth: the share of
// facets whose true error lies within +-2 sigma must be 93-97 % (95.4 % for a Gaussian
// error with the predicted sigma) at every noise level, for u and v, before and after the
// integration matrix. The hidden case "[.table]" runs the larger series of
// docs/validation.md (`dic_uncertainty_test "[.table]"`).

#include "grainflow/dic/uncertainty.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <random>

#include "grainflow/common/error.h"
#include "grainflow/dic/bspline.h"
#include "grainflow/dic/correlator.h"
#include "grainflow/dic/eulerian.h"
#include "grainflow/dic/facet_grid.h"
#include "grainflow/dic/integration_matrix.h"
#include "grainflow/dic/motion.h"
#include "grainflow/dic/speckle_pattern.h"
#include "grainflow/dic/synth.h"

using namespace grainflow::dic;

namespace {

// One share and its scatter: errors against predicted sigmas.
struct Tally {
  std::size_t facets = 0, within_u = 0, within_v = 0;
  double sigma_u = 0, sigma_v = 0;  // sums of the predicted sigma
  double error_u = 0, error_v = 0;  // sums of the error
  double error_uu = 0, error_vv = 0;
  void add(double eu, double ev, double su, double sv) {
    ++facets;
    within_u += std::abs(eu) <= 2 * su ? 1 : 0;
    within_v += std::abs(ev) <= 2 * sv ? 1 : 0;
    sigma_u += su;
    sigma_v += sv;
    error_u += eu;
    error_v += ev;
    error_uu += eu * eu;
    error_vv += ev * ev;
  }
  double share_u() const { return static_cast<double>(within_u) / static_cast<double>(facets); }
  double share_v() const { return static_cast<double>(within_v) / static_cast<double>(facets); }
  double mean_sigma_u() const { return sigma_u / static_cast<double>(facets); }
  double mean_sigma_v() const { return sigma_v / static_cast<double>(facets); }
  double std_u() const {
    const double n = static_cast<double>(facets), m = error_u / n;
    return std::sqrt(error_uu / n - m * m);
  }
  double std_v() const {
    const double n = static_cast<double>(facets), m = error_v / n;
    return std::sqrt(error_vv / n - m * m);
  }
};

struct SeriesParams {
  int size = 256;          // square image [px]
  int facet = 32, step = 16;
  int pairs = 4;           // per motion kind
  int integration_k = 3;   // for the second tally
  NoiseEstimator estimator = NoiseEstimator::residual;
  double given_noise = -1;  // [grey levels]; negative: estimated
  ShapeFunction shape = ShapeFunction::first;
};

struct Coverage {
  Tally facets, averaged;
  double noise_estimated = 0, noise_true = 0;  // mean over the pairs [grey levels]
};

// Pairs of frames 0 and 1 of random translations (subpixel parts uniform) and rotations
// about the image centre, each pair with its own speckle pattern and noise, 8 bit.
Coverage coverage(double noise_share, const SeriesParams& sp, std::uint64_t seed) {
  std::mt19937_64 random(seed);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  const FacetGrid grid(cv::Size(sp.size, sp.size),
                       FacetGridParams{sp.facet, sp.facet, sp.step, sp.step, {}, {}, 0.5});
  CorrelationParams cp;
  cp.search_margin = 8;
  cp.uncertainty.estimator = sp.estimator;
  cp.uncertainty.noise_level = sp.given_noise;
  cp.icgn.shape_function = sp.shape;
  const PairCorrelator correlator(grid, cp);
  Coverage out;
  int pair_count = 0;
  for (int kind = 0; kind < 2; ++kind) {
    for (int p = 0; p < sp.pairs; ++p) {
      SpeckleParams speckle;
      speckle.width = speckle.height = sp.size;
      speckle.seed = random();
      const SpecklePattern pattern(speckle);
      MotionParams motion;
      if (kind == 0) {
        motion.type = MotionParams::Type::translation;
        motion.ux = 3 * uniform(random);
        motion.uy = 3 * uniform(random);
      } else {
        motion.type = MotionParams::Type::rotation;
        motion.angle_deg = 1.5 * uniform(random);
        motion.centre_x = motion.centre_y = 0.5 * (sp.size - 1);
      }
      const Motion m(motion);
      CameraParams camera;
      camera.width = camera.height = sp.size;
      camera.noise_sigma = noise_share;
      camera.noise_seed = random();
      cv::Mat a, b;
      render_frame(pattern, m, 0, camera).convertTo(a, CV_32F);
      render_frame(pattern, m, 1, camera).convertTo(b, CV_32F);
      Field field = correlator.correlate(a, b);
      out.noise_estimated += field.noise_level;
      // 8-bit quantisation adds 1/sqrt(12) grey levels of uniform noise.
      out.noise_true += std::sqrt(std::pow(noise_share * 255, 2) + 1.0 / 12.0);
      ++pair_count;

      std::vector<double> error_u(field.size()), error_v(field.size());
      for (std::size_t i = 0; i < field.size(); ++i) {
        const auto d = m.displacement(grid.centre_x(i), grid.centre_y(i), 1);
        error_u[i] = field.u[i] - d[0];
        error_v[i] = field.v[i] - d[1];
        if (field.status[i] == FacetStatus::valid)
          out.facets.add(error_u[i], error_v[i], field.sigma_u[i], field.sigma_v[i]);
      }
      // The integration matrix as the correlator applies it, on the same field; the
      // truth of a mean is the mean of its members' truths (a block cut by the edge of
      // the field is not centred on its facet).
      Field smooth = field, truth = field;
      for (std::size_t i = 0; i < field.size(); ++i) {
        truth.u[i] = field.u[i] - error_u[i];
        truth.v[i] = field.v[i] - error_v[i];
      }
      apply_integration_matrix(truth, sp.integration_k);
      apply_integration_matrix(smooth, sp.integration_k);
      apply_integration_matrix_uncertainty(smooth.sigma_u, smooth, sp.integration_k, sp.facet,
                                           sp.facet);
      apply_integration_matrix_uncertainty(smooth.sigma_v, smooth, sp.integration_k, sp.facet,
                                           sp.facet);
      for (std::size_t i = 0; i < smooth.size(); ++i) {
        if (smooth.status[i] != FacetStatus::valid)
          continue;
        out.averaged.add(smooth.u[i] - truth.u[i], smooth.v[i] - truth.v[i], smooth.sigma_u[i],
                         smooth.sigma_v[i]);
      }
    }
  }
  out.noise_estimated /= pair_count;
  out.noise_true /= pair_count;
  return out;
}

void print(const char* what, double noise, const Coverage& c) {
  std::printf(
      "%s noise %.1f %%: sigma_n %.3f GL (true %.3f) | facets %zu: within 2 sigma u %.1f %% v "
      "%.1f %%, mean sigma u %.5f v %.5f, std of error u %.5f v %.5f | after 3x3: %.1f %% "
      "%.1f %%, mean sigma u %.5f v %.5f, std u %.5f v %.5f\n",
      what, noise * 100, c.noise_estimated, c.noise_true, c.facets.facets,
      100 * c.facets.share_u(), 100 * c.facets.share_v(), c.facets.mean_sigma_u(),
      c.facets.mean_sigma_v(), c.facets.std_u(), c.facets.std_v(), 100 * c.averaged.share_u(),
      100 * c.averaged.share_v(), c.averaged.mean_sigma_u(), c.averaged.mean_sigma_v(),
      c.averaged.std_u(), c.averaged.std_v());
}

}  // namespace

TEST_CASE("Immerkaer's estimator finds the noise of a flat noisy image", "[uncertainty]") {
  cv::Mat image(200, 300, CV_32F, cv::Scalar(100));
  cv::Mat noise(image.size(), CV_32F);
  cv::randn(noise, 0, 4.0);
  image += noise;
  CHECK(image_noise_level(image) == Approx(4.0).epsilon(0.03));
  // A plane adds nothing: the mask is blind to it.
  cv::Mat plane(image.size(), CV_32F);
  for (int y = 0; y < plane.rows; ++y)
    for (int x = 0; x < plane.cols; ++x)
      plane.at<float>(y, x) = static_cast<float>(0.3 * x - 0.2 * y);
  CHECK(image_noise_level(image + plane) == Approx(4.0).epsilon(0.03));
}

TEST_CASE("The spline's noise constants match noise through the B-spline images",
          "[uncertainty]") {
  cv::Mat noise(256, 256, CV_32F);
  cv::randn(noise, 0, 1.0);
  const BsplineImage spline(noise);
  cv::Mat value, gx, gy;
  spline.pixel_values_gradients(value, gx, gy);
  const cv::Rect inside(8, 8, 240, 240);
  cv::Scalar mean, sd;
  cv::meanStdDev(gx(inside), mean, sd);
  CHECK(sd[0] * sd[0] == Approx(spline_gradient_noise_variance()).epsilon(0.03));
  cv::meanStdDev(gy(inside), mean, sd);
  CHECK(sd[0] * sd[0] == Approx(spline_gradient_noise_variance()).epsilon(0.03));
  // The interpolant at half a pixel in x and y.
  double sum = 0;
  int count = 0;
  for (int y = 8; y < 248; y += 2) {
    for (int x = 8; x < 248; x += 2) {
      const double v = spline.value(x + 0.5, y + 0.5);
      sum += v * v;
      ++count;
    }
  }
  CHECK(sum / count == Approx(std::pow(spline_noise_variance(0.5), 2)).epsilon(0.03));
  CHECK(spline_noise_variance(0.0) == Approx(1.0));
  CHECK(spline_noise_variance(1.0) == Approx(1.0));
  CHECK(spline_noise_variance(0.5) < 0.8);
  std::printf("spline noise: gradient variance %.4f px^-2, interpolated variance at 0.25 %.4f, "
              "0.5 %.4f\n",
              spline_gradient_noise_variance(), spline_noise_variance(0.25),
              spline_noise_variance(0.5));
}

TEST_CASE("The residual noise level is the median over the facets it uses", "[uncertainty]") {
  // Residual variances of s^2 (1 + ratio^2 a) for s = 2, one misfit.
  const std::vector<double> variance{8.0, 5.0, 8.0, 400.0, 6.0};
  const std::vector<double> ratio{1.0, 0.5, 1.0, 1.0, 1.0};
  const std::vector<double> attenuation{1.0, 1.0, 1.0, 1.0, 0.5};
  CHECK(residual_noise_level(variance, ratio, attenuation, {1, 1, 1, 1, 1}) == Approx(2.0));
  CHECK(std::isnan(residual_noise_level(variance, ratio, attenuation, {0, 0, 0, 0, 0})));
}

TEST_CASE("A facet's uncertainty from its Hessian", "[uncertainty]") {
  // A diagonal Hessian: sigma_u^2 = (s_f^2 + ratio^2 s_g^2) / A_00
  // + ratio^2 s_g^2 c s_f^2 n / A_00^2 with A_00 = H_00 - c s_f^2 n.
  std::array<double, 36> h{};
  for (int i = 0; i < 6; ++i)
    h[7 * i] = 1e5 * (i + 1);
  const int w = 16;
  const double c = spline_gradient_noise_variance();
  const DisplacementUncertainty s = displacement_uncertainty(h, w, w, 2.0, 4.0, 0.5);
  const double a_u = 1e5 - c * 4.0 * w * w, a_v = 4e5 - c * 4.0 * w * w;
  const double n = w * w;
  CHECK(s.u == Approx(std::sqrt(8.0 / a_u + 4.0 * c * 4.0 * n / (a_u * a_u))));
  CHECK(s.v == Approx(std::sqrt(8.0 / a_v + 4.0 * c * 4.0 * n / (a_v * a_v))));
  // Noise-free reference: the plain s_g^2 H^-1.
  const DisplacementUncertainty t = displacement_uncertainty(h, w, w, 0.0, 4.0, 1.0);
  CHECK(t.u == Approx(std::sqrt(16.0 / 1e5)));
  // A singular Hessian has no uncertainty.
  CHECK(std::isnan(displacement_uncertainty(std::array<double, 36>{}, w, w, 1, 1, 1).u));
}

TEST_CASE("The integration matrix's uncertainty follows the facets' overlap", "[uncertainty]") {
  Field field(5, 5);
  field.spacing_x = field.spacing_y = 16;
  for (auto& s : field.status)
    s = FacetStatus::valid;
  std::vector<double> sigma(field.size(), 0.01);
  // Facets no larger than the step share no pixel: independent, sigma / k.
  auto independent = sigma;
  apply_integration_matrix_uncertainty(independent, field, 3, 16, 16);
  CHECK(independent[field.index(2, 2)] == Approx(0.01 / 3));
  // A corner block holds 2 x 2 facets.
  CHECK(independent[field.index(0, 0)] == Approx(0.01 / 2));
  // 32 px facets at step 16: neighbours share half their pixels in x (and in y).
  auto overlapping = sigma;
  apply_integration_matrix_uncertainty(overlapping, field, 3, 32, 32);
  // sum over the 3 x 3 block of rho_x rho_y = (3 + 2 * 2 * 0.5 + 0)^2 = 25 over 81.
  CHECK(overlapping[field.index(2, 2)] == Approx(0.01 * std::sqrt(25.0) / 9));
  // A facet not usable keeps its value and does not count.
  field.status[field.index(2, 1)] = FacetStatus::outlier;
  std::vector<double> with_hole(field.size(), 0.01);
  with_hole[field.index(2, 1)] = 7;
  apply_integration_matrix_uncertainty(with_hole, field, 3, 16, 16);
  CHECK(with_hole[field.index(2, 1)] == 7);
  CHECK(with_hole[field.index(2, 2)] == Approx(0.01 * std::sqrt(8.0) / 8));
  CHECK_THROWS_AS(apply_integration_matrix_uncertainty(sigma, field, 2, 16, 16),
                  grainflow::ConfigError);
}

TEST_CASE("The correlator propagates sigma through the integration matrix and to velocity",
          "[uncertainty]") {
  SpeckleParams speckle;
  speckle.width = speckle.height = 160;
  const SpecklePattern pattern(speckle);
  MotionParams motion;
  motion.ux = 0.4;
  motion.uy = -1.3;
  CameraParams camera;
  camera.width = camera.height = 160;
  camera.noise_sigma = 0.01;
  cv::Mat a, b;
  render_frame(pattern, Motion(motion), 0, camera).convertTo(a, CV_32F);
  render_frame(pattern, Motion(motion), 1, camera).convertTo(b, CV_32F);
  const FacetGrid grid(cv::Size(160, 160), FacetGridParams{});
  CorrelationParams cp;
  const Field plain = PairCorrelator(grid, cp).correlate(a, b);
  cp.integration_k = 3;
  const Field smooth = PairCorrelator(grid, cp).correlate(a, b);
  Field expected = plain;
  apply_integration_matrix(expected, 3);
  apply_integration_matrix_uncertainty(expected.sigma_u, expected, 3, 32, 32);
  apply_integration_matrix_uncertainty(expected.sigma_v, expected, 3, 32, 32);
  std::size_t valid = 0;
  for (std::size_t i = 0; i < plain.size(); ++i) {
    if (plain.status[i] != FacetStatus::valid)
      continue;
    ++valid;
    REQUIRE(std::isfinite(plain.sigma_u[i]));
    CHECK(plain.sigma_u[i] > 0);
    CHECK(smooth.sigma_u[i] == Approx(expected.sigma_u[i]));
    CHECK(smooth.sigma_v[i] == Approx(expected.sigma_v[i]));
    CHECK(smooth.sigma_u[i] < plain.sigma_u[i]);
  }
  CHECK(valid > plain.size() * 3 / 4);
  CHECK(plain.noise_level == Approx(smooth.noise_level));
  // Velocity: sigma times scale / |dt|, whatever the sign of dt and the y axis.
  PhysicalParams physical;
  physical.fps = 500;
  physical.metres_per_px = 2e-4;
  physical.y_up = true;
  const Kinematics k = kinematics(plain, grid, FramePair{3, 1}, physical, StrainParams{});
  CHECK(k.dt == Approx(-2.0 / 500));
  const std::size_t centre = plain.index(plain.nx / 2, plain.ny / 2);
  REQUIRE(plain.status[centre] == FacetStatus::valid);
  CHECK(k.sigma_vx[centre] == Approx(plain.sigma_u[centre] * 2e-4 * 250));
  CHECK(k.sigma_vy[centre] == Approx(plain.sigma_v[centre] * 2e-4 * 250));
}

TEST_CASE("A NaN noise level is refused", "[uncertainty]") {
  const FacetGrid grid(cv::Size(128, 128), FacetGridParams{});
  CorrelationParams cp;
  cp.uncertainty.noise_level = std::nan("");
  CHECK_THROWS_AS(PairCorrelator(grid, cp), grainflow::ConfigError);
}

TEST_CASE("Uncertainty is calibrated on noisy translations and rotations", "[uncertainty]") {
  SeriesParams sp;
  sp.pairs = 10;
  std::uint64_t seed = 2026;
  for (const double noise : {0.005, 0.01, 0.02, 0.03}) {
    const Coverage c = coverage(noise, sp, seed++);
    print("residual", noise, c);
    // The noise estimate from the residuals within 10 % of the truth.
    CHECK(c.noise_estimated == Approx(c.noise_true).epsilon(0.1));
    CHECK(c.facets.facets > 3500);
    CHECK(c.facets.share_u() >= 0.93);
    CHECK(c.facets.share_u() <= 0.97);
    CHECK(c.facets.share_v() >= 0.93);
    CHECK(c.facets.share_v() <= 0.97);
    // The mean predicted sigma against the measured scatter of the errors.
    CHECK(c.facets.mean_sigma_u() == Approx(c.facets.std_u()).epsilon(0.08));
    CHECK(c.facets.mean_sigma_v() == Approx(c.facets.std_v()).epsilon(0.08));
    CHECK(c.averaged.mean_sigma_u() == Approx(c.averaged.std_u()).epsilon(0.1));
    CHECK(c.averaged.mean_sigma_v() == Approx(c.averaged.std_v()).epsilon(0.1));
    CHECK(c.averaged.share_u() >= 0.93);
    CHECK(c.averaged.share_u() <= 0.97);
    CHECK(c.averaged.share_v() >= 0.93);
    CHECK(c.averaged.share_v() <= 0.97);
  }
}

TEST_CASE("Uncertainty is calibrated at second order (12 x 12 Hessian)", "[uncertainty]") {
  SeriesParams sp;
  sp.pairs = 4;
  sp.shape = ShapeFunction::second;
  SeriesParams first = sp;
  first.shape = ShapeFunction::first;
  std::uint64_t seed = 4052;
  for (const double noise : {0.01, 0.03}) {
    const Coverage c = coverage(noise, sp, seed);
    const Coverage f = coverage(noise, first, seed++);
    print("second order", noise, c);
    print("first order ", noise, f);
    CHECK(c.noise_estimated == Approx(c.noise_true).epsilon(0.1));
    CHECK(c.facets.facets > 1400);
    CHECK(c.facets.share_u() >= 0.93);
    CHECK(c.facets.share_u() <= 0.97);
    CHECK(c.facets.share_v() >= 0.93);
    CHECK(c.facets.share_v() <= 0.97);
    CHECK(c.facets.mean_sigma_u() == Approx(c.facets.std_u()).epsilon(0.1));
    CHECK(c.facets.mean_sigma_v() == Approx(c.facets.std_v()).epsilon(0.1));
    // Six more parameters on the same pixels: a larger random error, and a sigma that says so.
    CHECK(c.facets.mean_sigma_u() > 1.1 * f.facets.mean_sigma_u());
    CHECK(c.facets.std_u() > 1.1 * f.facets.std_u());
  }
}

TEST_CASE("A facet's second-order uncertainty reduces to the first-order one", "[uncertainty]") {
  // A 12 x 12 Hessian whose first-order block is that of the first-order case and whose
  // second-order terms are uncoupled and very stiff: the (u, u) entry is the first-order
  // one, up to the D coupling of u to the quadratic monomials (small against a stiff block).
  std::array<double, 36> h6{};
  std::array<double, 144> h12{};
  for (int i = 0; i < 6; ++i) {
    h6[7 * i] = 1e5 * (i + 1);
    h12[13 * i] = 1e5 * (i + 1);
  }
  for (int i = 6; i < 12; ++i)
    h12[13 * i] = 1e12;
  const int w = 16;
  const DisplacementUncertainty a = displacement_uncertainty(h6, w, w, 2.0, 4.0, 0.5);
  const DisplacementUncertainty b = displacement_uncertainty_second_order(h12, w, w, 2.0, 4.0, 0.5);
  CHECK(b.u == Approx(a.u).epsilon(1e-6));
  CHECK(b.v == Approx(a.v).epsilon(1e-6));
  CHECK(std::isnan(
      displacement_uncertainty_second_order(std::array<double, 144>{}, w, w, 1, 1, 1).u));
}

TEST_CASE("Calibration table of docs/validation.md", "[.table]") {
  SeriesParams sp;
  sp.pairs = 24;
  std::uint64_t seed = 7000;
  for (const double noise : {0.005, 0.01, 0.02, 0.03}) {
    print("residual", noise, coverage(noise, sp, seed));
    SeriesParams image = sp;
    image.estimator = NoiseEstimator::image;
    print("image   ", noise, coverage(noise, image, seed));
    SeriesParams given = sp;
    given.given_noise = std::sqrt(std::pow(noise * 255, 2) + 1.0 / 12.0);
    print("given   ", noise, coverage(noise, given, seed));
    SeriesParams apart = sp;
    apart.step = 32;
    print("step 32 ", noise, coverage(noise, apart, seed));
    ++seed;
  }
}
