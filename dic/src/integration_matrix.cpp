#include "grainflow/dic/integration_matrix.h"

#include <string>

#include "grainflow/common/error.h"

namespace grainflow::dic {

void check_integration_matrix_size(int k) {
  if (k <= 0 || k % 2 == 0) {
    throw ConfigError("integration matrix size " + std::to_string(k) +
                      ": must be odd and positive");
  }
}

void apply_integration_matrix(std::vector<double>& values, const Field& field, int k) {
  check_integration_matrix_size(k);
  if (k == 1)
    return;
  const int half = k / 2;
  std::vector<double> out = values;
  for (int iy = 0; iy < field.ny; ++iy) {
    for (int ix = 0; ix < field.nx; ++ix) {
      const std::size_t i = field.index(ix, iy);
      if (!field.usable(i))
        continue;
      double sum = 0;
      int count = 0;
      for (int y = std::max(0, iy - half); y <= std::min(field.ny - 1, iy + half); ++y) {
        for (int x = std::max(0, ix - half); x <= std::min(field.nx - 1, ix + half); ++x) {
          const std::size_t j = field.index(x, y);
          if (!field.usable(j))
            continue;
          sum += values[j];
          ++count;
        }
      }
      out[i] = sum / count;  // count >= 1: the centre itself is usable
    }
  }
  values.swap(out);
}

void apply_integration_matrix(Field& field, int k) {
  for (auto* values : {&field.u, &field.v, &field.dudx, &field.dudy, &field.dvdx, &field.dvdy}) {
    apply_integration_matrix(*values, field, k);
  }
}

}  // namespace grainflow::dic
