#pragma once
// Agreement of a measured and a simulated field over the points both cover. The
// difference is measured minus simulated (DIC - SPH).
//
// Threading: pure function.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace grainflow::compare {

struct Metrics {
  std::size_t count = 0;  // points both sides cover
  double coverage = 0;    // count / the points either side covers: the material's share [-]
  double bias = 0;        // mean difference
  double rmse = 0;        // root-mean-square difference
  double mae = 0;         // mean absolute difference
  double nrmse = 0;       // rmse / (max - min) of the measured field over the points [-]
  // Correlation coefficient of measured and simulated [-]; NaN where either field is
  // uniform over the points (its standard deviation below 1 % of its RMS value), where r
  // would correlate the other field's noise with a constant.
  double pearson = 0;
  // Share of the points with a known measurement uncertainty σ where |difference| ≤ 2σ:
  // about 0.95 where the two differ by the measurement's own error alone [-]; NaN where
  // no σ is known.
  double within_2_sigma = 0;
};

// `measured_usable` and `simulated_covered` mark where each field holds a value; the
// figures use the points where both do. With no such point every figure but coverage is
// NaN (there is nothing to compare, and zero would claim agreement); with no point that
// either covers, coverage is NaN too. `sigma`: the measurement's standard uncertainty per
// point (NaN where unknown), or nullptr.
Metrics compare_fields(const std::vector<double>& measured, const std::vector<double>& simulated,
                       const std::vector<std::uint8_t>& measured_usable,
                       const std::vector<std::uint8_t>& simulated_covered,
                       const std::vector<double>* sigma = nullptr);

}  // namespace grainflow::compare
