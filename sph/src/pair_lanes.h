#pragma once
// The lanes of four the 2-D and 3-D solvers' material pair sums run in (private to
// sph/src). Lane l sums the row entries l, l + 4, l + 8, …, and the four lane sums are
// added in one fixed order. The arithmetic on Double4 is lane-wise IEEE double
// precision, never fused or reassociated, so the sums have the same bits whichever
// instruction set runs them (two SSE2 registers in the portable copy, one AVX2 register
// in its clone, common/simd_clones.h). Rows are padded to whole lanes with null entries
// (the particle itself with a zero kernel term), which add exactly zero.
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace grainflow::sph::lanes {

using Double4 = double __attribute__((vector_size(32)));
constexpr std::size_t kLanes = 4;

inline std::size_t padded(std::size_t count) {
  return (count + kLanes - 1) / kLanes * kLanes;
}

inline Double4 load4(const void* p) {
  Double4 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

inline double lane_sum(const Double4& v) {
  return (v[0] + v[1]) + (v[2] + v[3]);
}

// A per-particle field of the neighbours j of four row entries, gathered lane by lane.
struct Gather4 {
  std::uint32_t j[kLanes];
  Double4 operator()(const double* field) const {
    return Double4{field[j[0]], field[j[1]], field[j[2]], field[j[3]]};
  }
};

}  // namespace grainflow::sph::lanes
