#include "grainflow/sph/verlet.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace grainflow::sph {

namespace {

// The rows of n query points from their candidates: for_each(i, f) calls f(j) for the
// candidates j of query point i, accept(i, j) tells the ones within the radius.
template <class ForEach, class Accept>
void build_rows(CandidateRows& rows, std::size_t n, ForEach&& for_each, Accept&& accept) {
  rows.offset.assign(n + 1, 0);
  const auto nn = static_cast<std::ptrdiff_t>(n);
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t ii = 0; ii < nn; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    std::size_t c = 0;
    for_each(i, [&](std::uint32_t j) { c += accept(i, j) ? 1 : 0; });
    rows.offset[i + 1] = c;
  }
  for (std::size_t i = 0; i < n; ++i)
    rows.offset[i + 1] += rows.offset[i];
  rows.index.resize(rows.offset[n]);
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t ii = 0; ii < nn; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    std::size_t c = rows.offset[i];
    for_each(i, [&](std::uint32_t j) {
      if (accept(i, j))
        rows.index[c++] = j;
    });
    std::sort(rows.index.begin() + static_cast<std::ptrdiff_t>(rows.offset[i]),
              rows.index.begin() + static_cast<std::ptrdiff_t>(c));
  }
}

}  // namespace

void CandidateRows::build(const CellList& cells, double radius, std::size_t n, const double* qx,
                          const double* qy, const double* px, const double* py, bool skip_self,
                          const std::uint8_t* keep) {
  const double cut2 = radius * radius;
  build_rows(
      *this, n, [&](std::size_t i, auto&& f) { cells.for_each_candidate(qx[i], qy[i], f); },
      [&](std::size_t i, std::uint32_t j) {
        const double dx = qx[i] - px[j], dy = qy[i] - py[j];
        return dx * dx + dy * dy < cut2 && !(skip_self && j == i) && (!keep || keep[j]);
      });
}

void CandidateRows::build(const CellList3& cells, double radius, std::size_t n, const double* qx,
                          const double* qy, const double* qz, const double* px, const double* py,
                          const double* pz) {
  const double cut2 = radius * radius;
  build_rows(
      *this, n, [&](std::size_t i, auto&& f) { cells.for_each_candidate(qx[i], qy[i], qz[i], f); },
      [&](std::size_t i, std::uint32_t j) {
        const double dx = qx[i] - px[j], dy = qy[i] - py[j], dz = qz[i] - pz[j];
        return dx * dx + dy * dy + dz * dz < cut2;
      });
}

template <int D>
bool CandidateOrigin<D>::stale(const Particles& p, const std::vector<Vector>& wall_displacement,
                               double skin) const {
  if (!valid_ || !(skin > 0.0) || x_[0].size() != p.size())
    return true;
  const auto x = positions(p);
  const auto n = static_cast<std::ptrdiff_t>(p.size());
  double moved2 = 0.0;
#pragma omp parallel for schedule(static) reduction(max : moved2)
  for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    double dx = x[0][i] - x_[0][i];
    double r2 = dx * dx;
    for (int d = 1; d < D; ++d) {
      dx = x[d][i] - x_[d][i];
      r2 += dx * dx;
    }
    moved2 = std::max(moved2, r2);
  }
  double wall_moved2 = 0.0;
  for (std::size_t w = 0; w < wall_displacement.size() && w < wall_displacement_.size(); ++w)
    wall_moved2 =
        std::max(wall_moved2, (wall_displacement[w] - wall_displacement_[w]).squaredNorm());
  const double moved = std::sqrt(moved2);
  return moved + std::max(moved, std::sqrt(wall_moved2)) >= skin;
}

template class CandidateOrigin<2>;
template class CandidateOrigin<3>;

}  // namespace grainflow::sph
