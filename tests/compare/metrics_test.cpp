#include "grainflow/compare/metrics.h"

#include "grainflow/compare/comparison.h"

#include <catch2/catch.hpp>
#include <cmath>

using grainflow::compare::compare_fields;

TEST_CASE("metrics of known differences", "[metrics]") {
  const std::vector<double> measured{1, 2, 3, 4, 100};
  const std::vector<double> simulated{1.5, 2.5, 3.5, 4.5, -7};
  const std::vector<std::uint8_t> both{1, 1, 1, 1, 0};
  const auto m = compare_fields(measured, simulated, both);
  CHECK(m.count == 4);
  CHECK(m.coverage == Approx(0.8));
  CHECK(m.bias == Approx(-0.5));
  CHECK(m.rmse == Approx(0.5));
  CHECK(m.mae == Approx(0.5));
  CHECK(m.nrmse == Approx(0.5 / 3));
  CHECK(m.pearson == Approx(1.0));
  const auto anti = compare_fields({1, 2, 3}, {3, 2, 1}, {1, 1, 1});
  CHECK(anti.pearson == Approx(-1.0));
  const auto none = compare_fields({1, 2}, {1, 2}, {0, 0});
  CHECK(none.count == 0);
  CHECK(std::isnan(none.rmse));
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
