#pragma once
// Verlet candidate rows (Verlet 1967) for the 2-D and the 3-D solver: the pairs within the
// kernel support plus a skin, found with a cell list (cell_list.h) and kept while the
// particles and walls have moved less than the skin allows, so that the neighbour rows
// of each step are filtered from them rather than searched for.
//
// Threading: CandidateRows::build() runs OpenMP loops (each writes only its own rows);
// the const queries may run from any number of threads at once. CandidateOrigin is
// used from one thread; stale() runs an OpenMP reduction (a max, exact in any order).

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "grainflow/sph/cell_list.h"
#include "grainflow/sph/particles.h"

namespace grainflow::sph {

// Verlet candidate rows (Verlet 1967), in 2-D and 3-D: per query point the points within
// the support plus a skin of where they were when the rows were built, sorted by index,
// so that the sums over them do not depend on when they were built (a restart sums in
// the order of the uninterrupted run). Rebuilt when the displacements since then may add
// up to the skin, after a re-sort, an outlet's removal and a gate's opening. Built in two
// passes, the counts and then the rows at their offsets: no row can overflow, and a
// dense spot costs room only where it is.
//
struct CandidateRows {
  std::vector<std::size_t> offset;  // points + 1
  std::vector<std::uint32_t> index;

  const std::uint32_t* row(std::size_t i) const { return index.data() + offset[i]; }
  std::uint32_t size(std::size_t i) const {
    return static_cast<std::uint32_t>(offset[i + 1] - offset[i]);
  }
  // For each of n query points q, the points p of `cells` within `radius`; with
  // `skip_self` (the query points are the points) a point is not its own candidate, and
  // with `keep` the points j with keep[j] == 0 are left out.
  void build(const CellList& cells, double radius, std::size_t n, const double* qx,
             const double* qy, const double* px, const double* py, bool skip_self = false,
             const std::uint8_t* keep = nullptr);
  void build(const CellList3& cells, double radius, std::size_t n, const double* qx,
             const double* qy, const double* qz, const double* px, const double* py,
             const double* pz);
};

// Where the particles and the walls were when candidate rows were built, and whether the
// rows may since have missed a pair within the support: two particles can each have
// moved by the largest particle displacement, a particle and a wall point by it and the
// largest wall displacement, and the rows hold every pair within support + skin of
// where it was. D is the number of dimensions (2 or 3); the displacement is summed x, y,
// z in that order.
template <int D>
class CandidateOrigin {
 public:
  static_assert(D == 2 || D == 3, "the solvers run in two or three dimensions");
  using Vector = Eigen::Matrix<double, D, 1>;

  // The rows were built now, with the walls displaced by `wall_displacement`.
  void record(const Particles& p, const std::vector<Vector>& wall_displacement) {
    const auto x = positions(p);
    for (int d = 0; d < D; ++d)
      x_[d].assign(x[d], x[d] + p.size());
    wall_displacement_ = wall_displacement;
    valid_ = true;
  }
  // The rows no longer fit the particles (re-sorted, removed) or the walls (a gate gone).
  void invalidate() { valid_ = false; }

  // Whether the rows must be rebuilt; `skin` is the skin's length (0: every step).
  bool stale(const Particles& p, const std::vector<Vector>& wall_displacement, double skin) const;

 private:
  static std::array<const double*, D> positions(const Particles& p) {
    if constexpr (D == 2)
      return {p.x.data(), p.y.data()};
    else
      return {p.x.data(), p.y.data(), p.z.data()};
  }

  std::array<std::vector<double>, D> x_;
  std::vector<Vector> wall_displacement_;
  bool valid_ = false;
};

// Compiled once, with OpenMP, in verlet.cpp.
extern template class CandidateOrigin<2>;
extern template class CandidateOrigin<3>;

}  // namespace grainflow::sph
