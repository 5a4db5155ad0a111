#include "grainflow/dic/validation.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace grainflow::dic {

namespace {

// At most the eight neighbours of a facet, in a fixed array: the median test runs for
// every facet of every pair, and a heap allocation each would cost more than the test.
struct Neighbours {
  std::array<double, 8> values{};
  std::size_t size = 0;
};

// Median of the values (reordered in place).
double median(Neighbours& n) {
  double* begin = n.values.data();
  const std::size_t mid = n.size / 2;
  std::nth_element(begin, begin + mid, begin + n.size);
  double m = begin[mid];
  if (n.size % 2 == 0)
    m = 0.5 * (m + *std::max_element(begin, begin + mid));
  return m;
}

// |U0 - Um| / (rm + eps) for one component over the given neighbour values.
double component_residual(double centre, Neighbours neighbours, double epsilon) {
  const double um = median(neighbours);
  for (std::size_t k = 0; k < neighbours.size; ++k)
    neighbours.values[k] = std::abs(neighbours.values[k] - um);
  const double rm = median(neighbours);
  return std::abs(centre - um) / (rm + epsilon);
}

}  // namespace

double normalised_median_residual(const Field& field, int ix, int iy, double epsilon,
                                  int min_neighbours) {
  Neighbours nu, nv;
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      const int x = ix + dx, y = iy + dy;
      if ((dx == 0 && dy == 0) || x < 0 || y < 0 || x >= field.nx || y >= field.ny)
        continue;
      const std::size_t j = field.index(x, y);
      if (!field.usable(j))
        continue;
      const double ox = -dx * field.spacing_x, oy = -dy * field.spacing_y;
      nu.values[nu.size++] = field.u[j] + field.dudx[j] * ox + field.dudy[j] * oy;
      nv.values[nv.size++] = field.v[j] + field.dvdx[j] * ox + field.dvdy[j] * oy;
    }
  }
  if (static_cast<int>(nu.size) < std::max(1, min_neighbours))
    return -1.0;
  const std::size_t i = field.index(ix, iy);
  const double ru = component_residual(field.u[i], nu, epsilon);
  const double rv = component_residual(field.v[i], nv, epsilon);
  return std::sqrt(ru * ru + rv * rv);
}

void validate(Field& field, const ValidationParams& params) {
  for (std::size_t i = 0; i < field.size(); ++i) {
    if (field.status[i] != FacetStatus::valid)
      continue;
    if (field.zncc[i] < params.min_zncc || field.peak_ratio[i] < params.min_peak_ratio) {
      field.status[i] = FacetStatus::low_correlation;
    }
  }
  if (params.median_test) {
    std::vector<unsigned char> outlier(field.size(), 0);
    for (int iy = 0; iy < field.ny; ++iy) {
      for (int ix = 0; ix < field.nx; ++ix) {
        const std::size_t i = field.index(ix, iy);
        if (field.status[i] != FacetStatus::valid)
          continue;
        const double r = normalised_median_residual(field, ix, iy, params.median_epsilon,
                                                    params.median_min_neighbours);
        outlier[i] = r > params.median_threshold ? 1 : 0;
      }
    }
    for (std::size_t i = 0; i < field.size(); ++i) {
      if (outlier[i])
        field.status[i] = FacetStatus::outlier;
    }
  }
  if (params.replace_outliers)
    replace_outliers(field);
}

void replace_outliers(Field& field) {
  // Means from the usable facets of the field before any replacement, so that the result
  // does not depend on the visiting order.
  std::vector<std::size_t> replaced;
  std::vector<std::array<double, 6>> values;
  for (int iy = 0; iy < field.ny; ++iy) {
    for (int ix = 0; ix < field.nx; ++ix) {
      const std::size_t i = field.index(ix, iy);
      if (field.status[i] != FacetStatus::outlier)
        continue;
      std::array<double, 6> sum{};
      int count = 0;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = ix + dx, y = iy + dy;
          if (x < 0 || y < 0 || x >= field.nx || y >= field.ny)
            continue;
          const std::size_t j = field.index(x, y);
          if (j == i || field.status[j] != FacetStatus::valid)
            continue;
          sum[0] += field.u[j];
          sum[1] += field.v[j];
          sum[2] += field.dudx[j];
          sum[3] += field.dudy[j];
          sum[4] += field.dvdx[j];
          sum[5] += field.dvdy[j];
          ++count;
        }
      }
      if (count == 0)
        continue;
      for (double& s : sum)
        s /= count;
      replaced.push_back(i);
      values.push_back(sum);
    }
  }
  for (std::size_t k = 0; k < replaced.size(); ++k) {
    const std::size_t i = replaced[k];
    field.u[i] = values[k][0];
    field.v[i] = values[k][1];
    field.dudx[i] = values[k][2];
    field.dudy[i] = values[k][3];
    field.dvdx[i] = values[k][4];
    field.dvdy[i] = values[k][5];
    field.status[i] = FacetStatus::replaced;
  }
}

}  // namespace grainflow::dic
