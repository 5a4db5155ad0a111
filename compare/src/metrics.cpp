#include "grainflow/compare/metrics.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

namespace grainflow::compare {

Metrics compare_fields(const std::vector<double>& measured, const std::vector<double>& simulated,
                       const std::vector<std::uint8_t>& measured_usable,
                       const std::vector<std::uint8_t>& simulated_covered,
                       const std::vector<double>* sigma) {
  assert(measured.size() == simulated.size() && measured.size() == measured_usable.size() &&
         measured.size() == simulated_covered.size());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::size_t size = measured.size();
  std::vector<std::uint8_t> both(size);
  std::size_t either = 0;
  for (std::size_t i = 0; i < size; ++i) {
    both[i] = measured_usable[i] && simulated_covered[i];
    either += measured_usable[i] || simulated_covered[i];
  }
  Metrics m;
  double sum_d = 0, sum_d2 = 0, sum_abs = 0, sum_a = 0, sum_b = 0, sum_a2 = 0, sum_b2 = 0;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (std::size_t i = 0; i < size; ++i) {
    if (!both[i])
      continue;
    const double d = measured[i] - simulated[i];
    ++m.count;
    sum_d += d;
    sum_d2 += d * d;
    sum_abs += std::abs(d);
    sum_a += measured[i];
    sum_b += simulated[i];
    sum_a2 += measured[i] * measured[i];
    sum_b2 += simulated[i] * simulated[i];
    lo = std::min(lo, measured[i]);
    hi = std::max(hi, measured[i]);
  }
  m.coverage = either ? static_cast<double>(m.count) / static_cast<double>(either) : nan;
  m.within_2_sigma = nan;
  if (m.count == 0) {
    m.bias = m.rmse = m.mae = m.nrmse = m.pearson = nan;
    return m;
  }
  if (sigma) {
    assert(sigma->size() == size);
    std::size_t known = 0, within = 0;
    for (std::size_t i = 0; i < size; ++i) {
      const double u = (*sigma)[i];
      if (!both[i] || !(u >= 0) || !std::isfinite(u))
        continue;
      ++known;
      within += std::abs(measured[i] - simulated[i]) <= 2.0 * u;
    }
    if (known)
      m.within_2_sigma = static_cast<double>(within) / static_cast<double>(known);
  }
  const double n = static_cast<double>(m.count);
  m.bias = sum_d / n;
  m.rmse = std::sqrt(sum_d2 / n);
  m.mae = sum_abs / n;
  m.nrmse = hi > lo ? m.rmse / (hi - lo) : std::numeric_limits<double>::quiet_NaN();
  // Two-pass covariance: numerically stable for fields with a large common offset.
  const double mean_a = sum_a / n, mean_b = sum_b / n;
  double saa = 0, sbb = 0, sab = 0;
  for (std::size_t i = 0; i < size; ++i) {
    if (!both[i])
      continue;
    const double a = measured[i] - mean_a, b = simulated[i] - mean_b;
    saa += a * a;
    sbb += b * b;
    sab += a * b;
  }
  // Uniform: the variance below (1 %)² of the mean square.
  const bool varies = saa > 1e-4 * sum_a2 && sbb > 1e-4 * sum_b2 && saa > 0 && sbb > 0;
  m.pearson = varies ? sab / std::sqrt(saa * sbb) : nan;
  return m;
}

}  // namespace grainflow::compare
