// DIC Challenge 1.0 samples 5 and 14 (Reu et al. 2018, doi 10.1007/s11340-017-0349-0)
// through the pipeline, when the shared data set is present next to the repository; a fresh clone
// without it passes with a warning. The full comparison (samples 5, 14, 15) is
// scripts/dic_challenge.py, its figures in docs/validation.md.

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "grainflow/dic/correlator.h"

namespace fs = std::filesystem;
using namespace grainflow::dic;

namespace {

// The shared DIC Challenge data beside the checkout (absent in a user's clone).
fs::path challenge_dir(const char* sample) {
  return fs::path(GRAINFLOW_SOURCE_DIR) / ".." / "shared" / "data" / "dic-challenge" / sample;
}

// An 8-bit sample image as float grey levels.
cv::Mat read_grey(const fs::path& path) {
  cv::Mat raw = cv::imread(path.string(), cv::IMREAD_GRAYSCALE), out;
  raw.convertTo(out, CV_32F);
  return out;
}

}  // namespace

TEST_CASE("DIC Challenge sample 5: 0.1 px translation in real camera noise", "[challenge]") {
  const fs::path dir = challenge_dir("sample05");
  if (!fs::exists(dir / "reference.tif")) {
    WARN("DIC Challenge data not found at " << dir.string() << ": not checked");
    return;
  }
  auto read = [&](const char* name) { return read_grey(dir / name); };
  const cv::Mat reference = read("reference.tif");
  FacetGridParams gp;
  gp.step_x = gp.step_y = 16;
  const FacetGrid grid(reference.size(), gp);
  const PairCorrelator correlator(grid, CorrelationParams{});
  for (const auto& [name, shift] : {std::pair{"x0.00_y0.00.tif", 0.0}, {"x0.10_y0.10.tif", 0.1}}) {
    const Field field = correlator.correlate(reference, read(name));
    double su = 0, sv = 0, squ = 0;
    double n = 0;
    for (std::size_t i = 0; i < field.size(); ++i) {
      if (!field.usable(i))
        continue;
      su += field.u[i] - shift;
      sv += field.v[i] - shift;
      squ += (field.u[i] - shift) * (field.u[i] - shift);
      ++n;
    }
    INFO(name);
    REQUIRE(n > 0.9 * static_cast<double>(field.size()));
    const double bias_u = su / n, bias_v = sv / n;
    const double std_u = std::sqrt(squ / n - bias_u * bias_u);
    // Published engines reach a few thousandths of a pixel on this sample.
    CHECK(std::abs(bias_u) < 0.006);
    CHECK(std::abs(bias_v) < 0.006);
    CHECK(std_u < 0.006);
  }
}

// Sample 14's highest frequencies (image L5, x >= 1536, periods down to about 90 px), where
// the first-order bias u''(w^2 - 1)/24 of 25 px facets reaches 0.01 px. The column-averaged
// u of the valid facets against the true u(x) of command.csv: its error regressed on that
// predicted bias is the share of the bias a shape function leaves (about 1 at first order,
// about 0 at second order); what remains of the error is random (the camera noise).
TEST_CASE("DIC Challenge sample 14: second order removes the shape function's bias",
          "[challenge]") {
  const fs::path dir = challenge_dir("sample14");
  if (!fs::exists(dir / "reference.tif")) {
    WARN("DIC Challenge data not found at " << dir.string() << ": not checked");
    return;
  }
  auto read = [&](const char* name) { return read_grey(dir / name); };
  std::vector<double> truth, strain;  // u [px] and exx [-] of L5 at x = 0, 1, ...
  {
    std::ifstream csv(dir / "command.csv");
    for (std::string line; std::getline(csv, line);) {
      std::stringstream fields(line);
      std::string cell;
      std::vector<double> row;
      while (std::getline(fields, cell, ','))
        row.push_back(std::stod(cell));
      REQUIRE(row.size() == 7);
      truth.push_back(row[5]);
      strain.push_back(row[6] * 1e-6);
    }
  }
  REQUIRE(truth.size() == 2048);
  const int w = 25;
  auto at = [](const std::vector<double>& values, double x) {
    const auto left = static_cast<std::size_t>(x);
    const double t = x - static_cast<double>(left);
    return (1 - t) * values[left] + t * values[left + 1];
  };
  auto predicted_bias = [&](double x) {
    const auto i = static_cast<std::size_t>(std::lround(x));
    return 0.5 * (strain[i + 1] - strain[i - 1]) * (w * w - 1) / 24.0;
  };
  const cv::Mat reference = read("reference.tif"), target = read("L5_amp0.1.tif");
  FacetGridParams gp;
  gp.facet_width = gp.facet_height = w;
  gp.step_x = 4;
  gp.step_y = 8;
  gp.roi = cv::Rect(1536 - 12, 0, 512 + 12, reference.rows);
  const FacetGrid grid(reference.size(), gp);
  struct Errors {
    double bias_share = 0, rms = 0;
  };
  auto errors = [&](ShapeFunction shape) {
    CorrelationParams cp;
    cp.icgn.shape_function = shape;
    const Field field = PairCorrelator(grid, cp).correlate(reference, target);
    double ep = 0, pp = 0, ee = 0;
    int columns = 0;
    for (int ix = 0; ix < field.nx; ++ix) {
      double u = 0;
      int n = 0;
      for (int iy = 0; iy < field.ny; ++iy) {
        const std::size_t i = field.index(ix, iy);
        if (field.status[i] == FacetStatus::valid) {
          u += field.u[i];
          ++n;
        }
      }
      const double x = grid.centre_x(field.index(ix, 0));
      if (n == 0 || x < 1536 || x > 2036)
        continue;
      const double error = u / n - at(truth, x), bias = predicted_bias(x);
      ep += error * bias;
      pp += bias * bias;
      ee += error * error;
      ++columns;
    }
    REQUIRE(columns > 100);
    return Errors{ep / pp, std::sqrt(ee / columns)};
  };
  const Errors first = errors(ShapeFunction::first);
  const Errors second = errors(ShapeFunction::second);
  WARN(
      "sample 14, L5, x >= 1536: share of the predicted bias in the column-mean error: first "
      "order "
      << first.bias_share << ", second " << second.bias_share << "; rms error " << first.rms
      << " px, " << second.rms << " px");
  // Measured: 0.84 and -0.06 (rms 0.0065 and 0.0068 px: the noise, doubled at second order,
  // takes what the bias gave back).
  CHECK(first.bias_share > 0.6);
  CHECK(std::abs(second.bias_share) < 0.3);
  CHECK(second.rms < 0.01);
}
