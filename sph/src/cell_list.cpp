#include "grainflow/sph/cell_list.h"

#include <cassert>
#include <limits>

namespace grainflow::sph {

void CellList::build(const double* x, const double* y, std::size_t n, double cell_size) {
  assert(cell_size > 0.0);
  order_.resize(n);
  cell_of_.resize(n);
  if (n == 0) {
    nx_ = ny_ = 0;
    start_.assign(1, 0);
    return;
  }
  double xmin = std::numeric_limits<double>::infinity(), ymin = xmin;
  double xmax = -xmin, ymax = -xmin;
  for (std::size_t i = 0; i < n; ++i) {
    xmin = std::min(xmin, x[i]);
    xmax = std::max(xmax, x[i]);
    ymin = std::min(ymin, y[i]);
    ymax = std::max(ymax, y[i]);
  }
  x0_ = xmin;
  y0_ = ymin;
  inv_size_ = 1.0 / cell_size;
  nx_ = static_cast<long>((xmax - xmin) * inv_size_) + 1;
  ny_ = static_cast<long>((ymax - ymin) * inv_size_) + 1;
  const std::size_t cells = static_cast<std::size_t>(nx_ * ny_);
  start_.assign(cells + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const long cx = std::min(cell_coord(x[i], x0_), nx_ - 1);
    const long cy = std::min(cell_coord(y[i], y0_), ny_ - 1);
    const auto c = static_cast<std::uint32_t>(cy * nx_ + cx);
    cell_of_[i] = c;
    ++start_[c + 1];
  }
  for (std::size_t c = 0; c < cells; ++c)
    start_[c + 1] += start_[c];
  // A counting sort that keeps the input order inside each cell: stable, so the
  // neighbour order (and every floating-point sum) is reproducible.
  std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i)
    order_[fill[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
}

void CellList3::build(const double* x, const double* y, const double* z, std::size_t n,
                      double radius, int span) {
  assert(radius > 0.0 && span >= 1);
  order_.resize(n);
  cell_of_.resize(n);
  if (n == 0) {
    nx_ = ny_ = nz_ = 0;
    start_.assign(1, 0);
    return;
  }
  const double inf = std::numeric_limits<double>::infinity();
  double lo[3] = {inf, inf, inf}, hi[3] = {-inf, -inf, -inf};
  for (std::size_t i = 0; i < n; ++i) {
    const double p[3] = {x[i], y[i], z[i]};
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], p[a]);
      hi[a] = std::max(hi[a], p[a]);
    }
  }
  x0_ = lo[0];
  y0_ = lo[1];
  z0_ = lo[2];
  auto cells_along = [&](int a, double inv) { return static_cast<long>((hi[a] - lo[a]) * inv) + 1; };
  // Finer cells only while they stay few beside the points (a sparse spray of grains
  // over a large box would otherwise make a grid far larger than the particles).
  span_ = 1;
  for (long s = span; s > 1; --s) {
    const double inv = static_cast<double>(s) / radius;
    const double fine = static_cast<double>(cells_along(0, inv)) *
                        static_cast<double>(cells_along(1, inv)) *
                        static_cast<double>(cells_along(2, inv));
    if (fine <= 8.0 * static_cast<double>(n) + 4096.0) {
      span_ = s;
      break;
    }
  }
  inv_size_ = static_cast<double>(span_) / radius;
  nx_ = cells_along(0, inv_size_);
  ny_ = cells_along(1, inv_size_);
  nz_ = cells_along(2, inv_size_);
  const auto cells = static_cast<std::size_t>(nx_ * ny_ * nz_);
  start_.assign(cells + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const long cx = std::min(coord(x[i], x0_), nx_ - 1);
    const long cy = std::min(coord(y[i], y0_), ny_ - 1);
    const long cz = std::min(coord(z[i], z0_), nz_ - 1);
    const auto c = static_cast<std::uint32_t>((cz * ny_ + cy) * nx_ + cx);
    cell_of_[i] = c;
    ++start_[c + 1];
  }
  for (std::size_t c = 0; c < cells; ++c)
    start_[c + 1] += start_[c];
  std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);  // stable, as in 2-D
  for (std::size_t i = 0; i < n; ++i)
    order_[fill[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
}

}  // namespace grainflow::sph
