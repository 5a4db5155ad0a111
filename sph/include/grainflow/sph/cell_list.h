#pragma once
// Cell-linked list for the fixed-radius neighbour search (Monaghan & Gingold 1983;
// Dominguez et al. 2011 for the sorted variant). Points are binned into square cells
// of side ≥ the kernel support over their bounding box; order() lists the points cell
// by cell (row-major), so the three horizontally adjacent cells of one row are one
// contiguous range. A query visits three such ranges in a fixed order, which makes
// gather loops over it deterministic: the result does not depend on the thread count.
//
// Threading: build() from one thread; the const queries may run from any number of
// threads at once.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace grainflow::sph {

class CellList {
 public:
  // Bins n points. cell_size must be > 0; an empty set is allowed.
  void build(const double* x, const double* y, std::size_t n, double cell_size);

  // Calls f(j) for every point j in the 3×3 cells around (px, py), cell row by cell row.
  // The caller tests the distance. (px, py) may lie outside the bounding box.
  template <class F>
  void for_each_candidate(double px, double py, F&& f) const {
    if (order_.empty())
      return;
    const long cx = cell_coord(px, x0_), cy = cell_coord(py, y0_);
    const long c0 = std::max(cx - 1, 0L), c1 = std::min(cx + 1, nx_ - 1);
    if (c0 > c1)
      return;
    const long r0 = std::max(cy - 1, 0L), r1 = std::min(cy + 1, ny_ - 1);
    for (long r = r0; r <= r1; ++r) {
      const std::uint32_t begin = start_[static_cast<std::size_t>(r * nx_ + c0)];
      const std::uint32_t end = start_[static_cast<std::size_t>(r * nx_ + c1 + 1)];
      for (std::uint32_t k = begin; k < end; ++k)
        f(order_[k]);
    }
  }

  // Point indices sorted by cell; permuting the particle arrays by it restores locality.
  const std::vector<std::uint32_t>& order() const { return order_; }
  long cells_x() const { return nx_; }
  long cells_y() const { return ny_; }

 private:
  long cell_coord(double p, double origin) const {
    return static_cast<long>(std::floor((p - origin) * inv_size_));
  }
  double x0_ = 0.0, y0_ = 0.0, inv_size_ = 1.0;
  long nx_ = 0, ny_ = 0;
  std::vector<std::uint32_t> start_;  // (nx*ny + 1) offsets into order_
  std::vector<std::uint32_t> order_;
  std::vector<std::uint32_t> cell_of_;
};

// The 3-D cell list: cubic cells, listed x fastest, then y, then z, so a query's cells
// along x are one contiguous range and it visits the ranges in a fixed order. With
// `span` s the cells are radius/s wide and a query visits (2s + 1)³ of them: s = 2 tests
// 15.6 r³ of space around each point instead of 27 r³ (s = 1).
class CellList3 {
 public:
  // Bins n points for queries within `radius`.
  void build(const double* x, const double* y, const double* z, std::size_t n, double radius,
             int span = 1);

  // Calls f(j) for every point j in the (2 span + 1)³ cells around (px, py, pz).
  template <class F>
  void for_each_candidate(double px, double py, double pz, F&& f) const {
    if (order_.empty())
      return;
    const long cx = coord(px, x0_), cy = coord(py, y0_), cz = coord(pz, z0_);
    const long c0 = std::max(cx - span_, 0L), c1 = std::min(cx + span_, nx_ - 1);
    const long r0 = std::max(cy - span_, 0L), r1 = std::min(cy + span_, ny_ - 1);
    const long s0 = std::max(cz - span_, 0L), s1 = std::min(cz + span_, nz_ - 1);
    if (c0 > c1 || r0 > r1 || s0 > s1)
      return;
    for (long s = s0; s <= s1; ++s)
      for (long r = r0; r <= r1; ++r) {
        const std::size_t row = static_cast<std::size_t>((s * ny_ + r) * nx_);
        const std::uint32_t begin = start_[row + static_cast<std::size_t>(c0)];
        const std::uint32_t end = start_[row + static_cast<std::size_t>(c1) + 1];
        for (std::uint32_t k = begin; k < end; ++k)
          f(order_[k]);
      }
  }

  const std::vector<std::uint32_t>& order() const { return order_; }

 private:
  long coord(double p, double origin) const {
    return static_cast<long>(std::floor((p - origin) * inv_size_));
  }
  double x0_ = 0.0, y0_ = 0.0, z0_ = 0.0, inv_size_ = 1.0;
  long nx_ = 0, ny_ = 0, nz_ = 0, span_ = 1;
  std::vector<std::uint32_t> start_;
  std::vector<std::uint32_t> order_;
  std::vector<std::uint32_t> cell_of_;
};

}  // namespace grainflow::sph
