#include "grainflow/compare/metrics.h"

#include "grainflow/compare/comparison.h"

#include <catch2/catch.hpp>
#include <cmath>

using grainflow::compare::compare_fields;

TEST_CASE("metrics of known differences", "[metrics]") {
  const std::vector<double> measured{1, 2, 3, 4, 100, 0};
  const std::vector<double> simulated{1.5, 2.5, 3.5, 4.5, -7, 0};
  // The fifth point the simulation does not cover, the sixth neither side.
  const std::vector<std::uint8_t> usable{1, 1, 1, 1, 1, 0}, covered{1, 1, 1, 1, 0, 0};
  const auto m = compare_fields(measured, simulated, usable, covered);
  CHECK(m.count == 4);
  CHECK(m.coverage == Approx(0.8));  // of the five points with material
  CHECK(m.bias == Approx(-0.5));
  CHECK(m.rmse == Approx(0.5));
  CHECK(m.mae == Approx(0.5));
  CHECK(m.nrmse == Approx(0.5 / 3));
  CHECK(m.pearson == Approx(1.0));
  const auto anti = compare_fields({1, 2, 3}, {3, 2, 1}, {1, 1, 1}, {1, 1, 1});
  CHECK(anti.pearson == Approx(-1.0));
  const auto none = compare_fields({1, 2}, {1, 2}, {0, 1}, {1, 0});
  CHECK(none.count == 0);
  CHECK(none.coverage == 0);
  CHECK(std::isnan(none.rmse));
  CHECK(std::isnan(compare_fields({1}, {1}, {0}, {0}).coverage));
}

TEST_CASE("Pearson r is undefined on a uniform field", "[metrics]") {
  // 0.8 % noise on a uniform 0.3 m/s measured against a uniform simulation: r would be
  // the correlation of noise with a constant (it read -0.004), so it is NaN; the other
  // figures say how well they agree.
  std::vector<double> measured, simulated;
  for (int k = 0; k < 400; ++k) {
    measured.push_back(0.3 * (1.0 + 0.008 * std::sin(1.7 * k)));
    simulated.push_back(0.3 * (1.0 + 1e-7 * std::cos(0.3 * k)));
  }
  const std::vector<std::uint8_t> all(measured.size(), 1);
  const auto uniform = compare_fields(measured, simulated, all, all);
  CHECK(std::isnan(uniform.pearson));
  CHECK(uniform.rmse == Approx(0.3 * 0.008 / std::sqrt(2.0)).epsilon(0.05));
  // The same noise on a field that varies by 10 %: r is defined, and near 1.
  for (int k = 0; k < 400; ++k) {
    const double ramp = 1.0 + 0.1 * k / 400.0;
    measured[static_cast<std::size_t>(k)] = 0.3 * ramp * (1.0 + 0.008 * std::sin(1.7 * k));
    simulated[static_cast<std::size_t>(k)] = 0.3 * ramp;
  }
  const auto ramp = compare_fields(measured, simulated, all, all);
  INFO("r on the ramp " << ramp.pearson);
  CHECK(ramp.pearson > 0.9);
}

TEST_CASE("difference maps are limited by the differences' own spread", "[metrics]") {
  // 0.02 m/s RMSE-like noise (a fixed pattern of +-0.01 .. +-0.03) and 1 % of 0.3 m/s
  // outliers at the material's edge: the limit is the 98th percentile of |difference|,
  // 0.03, where the largest value (0.3) would wash the map out.
  std::vector<double> differences;
  for (int k = 0; k < 990; ++k)
    differences.push_back((k % 2 ? 1 : -1) * (0.01 + 0.02 * (k % 3) / 2.0));
  for (int k = 0; k < 10; ++k)
    differences.push_back(0.3);
  CHECK(grainflow::compare::difference_limit(differences, 98) == Approx(0.03));
  CHECK(grainflow::compare::difference_limit(differences, 100) == Approx(0.3));
  CHECK(grainflow::compare::difference_limit({}, 98) == 1.0);
  CHECK(grainflow::compare::difference_limit({0.0, 0.0}, 98) == 1.0);
}
