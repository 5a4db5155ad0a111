// The closed loop on a small shear flow: particles carrying a known shear-band flow are
// rendered as a speckle series, correlated by the DIC engine, and compared with their own
// velocity filtered the way the DIC measures. What remains is the DIC engine's error on
// a granular-like flow; docs/validation.md explains the bound.

#include <catch2/catch.hpp>
#include <cmath>

#include "grainflow/compare/measurement_filter.h"
#include "grainflow/compare/metrics.h"
#include "grainflow/compare/render.h"
#include "grainflow/dic/correlator.h"

using namespace grainflow::compare;
namespace dic = grainflow::dic;

namespace {

constexpr double plug_speed = 0.1;                                              // m/s, down
constexpr double plug_centre = 0.0128, plug_width = 0.008, band_width = 0.003;  // m

double plug_velocity(double x) {
  const double s = band_width / 1.8;
  return -plug_speed * 0.5 *
         (std::erf((x - (plug_centre - 0.5 * plug_width)) / s) -
          std::erf((x - (plug_centre + 0.5 * plug_width)) / s));
}

// The flow is steady and x never changes, so every particle's position is exact in time.
ParticleSnapshot shear_flow(double t, double dx) {
  ParticleSnapshot s;
  s.time = t;
  std::int64_t id = 0;
  for (double y = -0.004; y < 0.024; y += dx) {
    for (double x = -0.004; x < 0.030; x += dx) {
      s.id.push_back(id++);
      s.x.push_back(x);
      s.y.push_back(y + plug_velocity(x) * t);
      s.volume.push_back(dx * dx);
    }
  }
  return s;
}

cv::Mat to_float(const cv::Mat& image) {
  cv::Mat f;
  image.convertTo(f, CV_32F);
  return f;
}

}  // namespace

TEST_CASE("closed loop: DIC on a rendered shear flow recovers the filtered flow", "[loop]") {
  const double dx = 2e-4, h = 1.3 * dx, fps = 1000;
  const int width = 256, height = 192;
  Alignment align;
  set_scale(align, 1e-4);  // 1 px per frame in the plug
  align.origin_y = height;

  const auto reference = shear_flow(0, dx);
  dic::SpeckleParams speckle;
  speckle.seed = 5;
  const MaterialSpeckles speckles(reference, speckle, align, h);
  dic::CameraParams camera;
  camera.width = width;
  camera.height = height;
  camera.noise_sigma = 0.01;
  std::vector<cv::Mat> frames;
  for (int n = 0; n < 3; ++n) {
    const auto now = shear_flow(n / fps, dx);
    frames.push_back(to_float(dic::apply_camera(
        dic::render_spots(speckles.spots_at(now), speckles.background(), width, height), n,
        camera)));
  }

  dic::FacetGridParams gp;
  gp.facet_width = gp.facet_height = 32;
  gp.step_x = gp.step_y = 16;
  const dic::FacetGrid grid(cv::Size(width, height), gp);
  dic::CorrelationParams cp;
  cp.search_margin = 4;
  cp.integration_k = 3;
  const dic::PairCorrelator correlator(grid, cp);

  FacetLayout layout;
  for (int ix = 0; ix < grid.nx(); ++ix)
    layout.centre_x.push_back(grid.x(ix));
  for (int iy = 0; iy < grid.ny(); ++iy)
    layout.centre_y.push_back(grid.y(iy));
  layout.facet_width = layout.facet_height = 32;
  ResampleParams rp;
  rp.smoothing_length = h;
  MeasurementFilterParams fp;
  fp.integration_k = 3;

  for (int pair = 0; pair < 2; ++pair) {
    const dic::Field field = correlator.correlate(frames[pair], frames[pair + 1]);
    // The particles' velocity at the pair's first frame (the flow is steady).
    const auto at = shear_flow(pair / fps, dx);
    ParticleField particles;
    particles.x = at.x;
    particles.y = at.y;
    particles.volume = at.volume;
    for (const double x : at.x) {
      particles.vx.push_back(0);
      particles.vy.push_back(plug_velocity(x));
    }
    const auto simulated = simulate_measurement(particles, align, layout, rp, fp);
    std::vector<double> measured_vy(grid.size()), measured_vx(grid.size());
    std::vector<std::uint8_t> usable(grid.size());
    for (std::size_t i = 0; i < grid.size(); ++i) {
      measured_vx[i] = field.u[i] * align.scale_x * fps;  // image axes, m/s
      measured_vy[i] = field.v[i] * align.scale_x * fps;
      usable[i] = field.usable(i);
    }
    std::vector<double> sigma_vy(grid.size());
    for (std::size_t i = 0; i < grid.size(); ++i)
      sigma_vy[i] = field.sigma_v[i] * align.scale_x * fps;
    const Metrics vy =
        compare_fields(measured_vy, simulated.vy, usable, simulated.covered, &sigma_vy);
    const Metrics vx = compare_fields(measured_vx, simulated.vx, usable, simulated.covered);
    INFO("facets: " << field.count(dic::FacetStatus::valid) << " valid, "
                    << field.count(dic::FacetStatus::low_correlation) << " low correlation, "
                    << field.count(dic::FacetStatus::outlier) << " outliers of " << field.size());
    INFO("pair " << pair << ": vy rmse " << vy.rmse << " m/s, bias " << vy.bias << ", r "
                 << vy.pearson << ", coverage " << vy.coverage << ", within 2 sigma "
                 << vy.within_2_sigma << "; vx rmse " << vx.rmse);
    CHECK(vy.coverage > 0.9);  // facets the plug carries out of the image are rejected
    // 0.02 px/frame = 2e-3 m/s here: see docs/validation.md (closed loop).
    CHECK(vy.rmse < 2e-3);
    // The DIC's own uncertainty covers most of the difference (0.88 measured; the bands'
    // shape-function error is not in σ, so not the 0.95 of a calibrated σ alone).
    CHECK(vy.within_2_sigma > 0.8);
    CHECK(std::abs(vy.bias) < 1e-3);
    CHECK(vy.pearson > 0.995);
    CHECK(vx.rmse < 2e-3);
  }
}
