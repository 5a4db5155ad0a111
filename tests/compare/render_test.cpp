#include "grainflow/compare/render.h"

#include <catch2/catch.hpp>
#include <cmath>

#include "grainflow/common/error.h"

using namespace grainflow::compare;
namespace dic = grainflow::dic;

namespace {
// A block of particles on a square lattice, moved by x -> x + d + G (x - x0).
ParticleSnapshot block(double time, double dx, const std::array<double, 2>& d,
                       const std::array<double, 4>& G = {0, 0, 0, 0}) {
  ParticleSnapshot s;
  s.time = time;
  std::int64_t id = 0;
  for (double y = 0.5 * dx; y < 0.012; y += dx) {
    for (double x = 0.5 * dx; x < 0.012; x += dx) {
      const double rx = x - 0.006, ry = y - 0.006;
      s.id.push_back(id++);
      s.x.push_back(x + d[0] + G[0] * rx + G[1] * ry);
      s.y.push_back(y + d[1] + G[2] * rx + G[3] * ry);
      s.volume.push_back(dx * dx);
    }
  }
  return s;
}

Alignment camera_alignment() {
  Alignment a;
  set_scale(a, 1e-4);  // 120 x 120 px block
  a.origin_x = 4;
  a.origin_y = 124;
  return a;
}
}  // namespace

TEST_CASE("snapshots interpolate particle by particle", "[render]") {
  const auto a = block(0.0, 5e-4, {0, 0});
  auto b = block(0.1, 5e-4, {0.001, -0.002});
  b.id.erase(b.id.begin());  // particle 0 left through an outlet
  b.x.erase(b.x.begin());
  b.y.erase(b.y.begin());
  b.volume.erase(b.volume.begin());
  const auto mid = interpolate_snapshots({a, b}, 0.025);
  CHECK(mid.size() == a.size() - 1);
  CHECK(mid.x[0] == Approx(a.x[1] + 0.25 * 0.001));
  CHECK(mid.y[0] == Approx(a.y[1] - 0.25 * 0.002));
  CHECK_THROWS_AS(interpolate_snapshots({a, b}, 0.2), grainflow::InputError);
}

TEST_CASE("speckles carried by a translated block move exactly with it", "[render]") {
  const double dx = 5e-4, h = 1.3 * dx;
  const Alignment align = camera_alignment();
  const auto reference = block(0, dx, {0, 0});
  dic::SpeckleParams speckle;
  speckle.seed = 3;
  const MaterialSpeckles speckles(reference, speckle, align, h);
  REQUIRE(speckles.size() > 150);
  // 3 px right and 2 px up the image: +x, +y in the simulation.
  const auto moved = block(1, dx, {3 * align.scale_x, 2 * align.scale_y});
  const cv::Mat f0 = dic::render_spots(speckles.spots_at(reference), 0.1, 128, 128);
  const cv::Mat f1 = dic::render_spots(speckles.spots_at(moved), 0.1, 128, 128);
  const cv::Rect inner(20, 30, 80, 70);
  const cv::Mat shifted = f1(inner + cv::Point(3, -2));
  CHECK(cv::norm(shifted, f0(inner), cv::NORM_INF) < 1e-9);
  CHECK(cv::norm(f1(inner), f0(inner), cv::NORM_INF) > 0.1);

  const auto truth = true_displacement(reference, moved, align, h, 128, 128);
  CHECK(truth.covered.at<std::uint8_t>(60, 60) == 1);
  CHECK(truth.u.at<float>(60, 60) == Approx(3.0).margin(1e-4));
  CHECK(truth.v.at<float>(60, 60) == Approx(-2.0).margin(1e-4));
  CHECK(truth.covered.at<std::uint8_t>(2, 2) == 0);  // outside the block
}

TEST_CASE("speckles deform with a homogeneous shear of the particles", "[render]") {
  const double dx = 5e-4, h = 1.3 * dx;
  const Alignment align = camera_alignment();
  const auto reference = block(0, dx, {0, 0});
  dic::SpeckleParams speckle;
  const MaterialSpeckles speckles(reference, speckle, align, h);
  const double shear = 0.2;  // dX/dY in the simulation
  const auto sheared = block(1, dx, {0, 0}, {0, shear, 0, 0});
  const auto spots = speckles.spots_at(sheared);
  REQUIRE(spots.size() == speckles.size());
  // F = [[1, shear], [0, 1]] in the simulation is [[1, -shear], [0, 1]] in image axes,
  // where y is flipped.
  const double s = -shear;
  int checked = 0;
  for (const auto& spot : spots) {
    // (F F^T)^-1 for F = [[1, s], [0, 1]] is [[1, -s], [-s, 1 + s^2]].
    const double r2 = 1.0 / spot.m_xx;  // m_xx = 1 / r^2
    CHECK(spot.m_xy * r2 == Approx(-s).margin(1e-9));
    CHECK(spot.m_yy * r2 == Approx(1 + s * s).margin(1e-9));
    ++checked;
  }
  CHECK(checked > 150);
}

TEST_CASE("walls are drawn where the alignment puts them", "[render]") {
  cv::Mat ideal(128, 128, CV_64F, cv::Scalar(1.0));
  const Alignment align = camera_alignment();
  draw_walls(ideal, {{{0.0, 0.0}, {0.0, 0.012}}}, align, 2, 0.0);  // the block's left edge
  CHECK(ideal.at<double>(60, 4) < 0.5);
  CHECK(ideal.at<double>(60, 40) == 1.0);
}

TEST_CASE("speckles follow the material through an anisotropic camera mapping", "[render]") {
  const double dx = 5e-4, h = 1.3 * dx;
  Alignment align = camera_alignment();
  align.scale_y = 2e-4;  // a pixel twice as tall in the object: the block is 120 x 60 px
  align.origin_y = 100;
  const auto reference = block(0, dx, {0, 0});
  dic::SpeckleParams speckle;
  speckle.seed = 5;
  const MaterialSpeckles speckles(reference, speckle, align, h);
  REQUIRE(speckles.size() > 60);
  // 3 px right and 2 px up the image: 0.3 mm along x, 0.4 mm along y.
  const auto moved = block(1, dx, {3 * align.scale_x, 2 * align.scale_y});
  const cv::Mat f0 = dic::render_spots(speckles.spots_at(reference), 0.1, 128, 128);
  const cv::Mat f1 = dic::render_spots(speckles.spots_at(moved), 0.1, 128, 128);
  const cv::Rect inner(20, 50, 80, 40);
  CHECK(cv::norm(f1(inner + cv::Point(3, -2)), f0(inner), cv::NORM_INF) < 1e-9);
  const auto truth = true_displacement(reference, moved, align, h, 128, 128);
  REQUIRE(truth.covered.at<std::uint8_t>(70, 60) == 1);
  CHECK(truth.u.at<float>(70, 60) == Approx(3.0).margin(1e-4));
  CHECK(truth.v.at<float>(70, 60) == Approx(-2.0).margin(1e-4));
  // A simulated shear dX/dY = 0.2 is seen as -0.2 scale_y / scale_x = -0.4 in image axes.
  const auto sheared = block(1, dx, {0, 0}, {0, 0.2, 0, 0});
  const auto spots = speckles.spots_at(sheared);
  REQUIRE(spots.size() == speckles.size());
  const double s = -0.4;
  for (const auto& spot : spots) {
    const double r2 = 1.0 / spot.m_xx;
    CHECK(spot.m_xy * r2 == Approx(-s).margin(1e-9));
    CHECK(spot.m_yy * r2 == Approx(1 + s * s).margin(1e-9));
  }
}
