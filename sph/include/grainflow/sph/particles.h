#pragma once
// The particle state of the SPH solver in structure-of-arrays form: every field is one
// contiguous array indexed by particle, so the neighbour loops stream through memory.
// Stress is the Cauchy stress (tension positive). In 2-D: the in-plane components xx, yy,
// xy and the out-of-plane (plane strain) or hoop (axisymmetry) normal component zz. In
// 3-D (dim = 3) the z arrays and the shear components xz, yz are there as well; in 2-D
// they stay empty, so a 2-D run carries and copies nothing it does not use.
//
// Threading: plain data; the solver writes each particle's entries from one thread.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace grainflow::sph {

struct Particles {
  int dim = 2;                                // 2 or 3
  std::vector<double> x, y;                   // position [m]
  std::vector<double> vx, vy;                 // velocity [m/s]
  std::vector<double> ax, ay;                 // acceleration of the last force evaluation [m/s²]
  std::vector<double> mass;                   // [kg per metre of depth]
  std::vector<double> density;                // [kg/m³]
  std::vector<double> sxx, syy, sxy, szz;     // Cauchy stress [Pa], tension positive
  std::vector<double> plastic_strain;         // accumulated equivalent plastic strain [-]
  std::vector<double> volumetric_strain;      // accumulated volumetric strain ε_v [-]
  std::vector<double> volumetric_strain_min;  // most compressive ε_v reached (Krieg model)
  std::vector<std::int32_t> material;         // index into the scenario's material list
  std::vector<std::int64_t> id;               // stable identity, kept through sorting/removal
  std::vector<double> z, vz, az, sxz, syz;    // 3-D only (y is up in every geometry)

  std::size_t size() const { return x.size(); }
  void resize(std::size_t n);
  // Appends one particle at rest with zero stress.
  void add(double px, double py, double m, double rho, std::int32_t mat, std::int64_t pid);
  // 3-D: the same at (px, py, pz).
  void add(double px, double py, double pz, double m, double rho, std::int32_t mat,
           std::int64_t pid);
  // Reorders every array: new entry k is old entry order[k].
  void permute(const std::vector<std::uint32_t>& order);
  // Appends every particle of `other` (ids as they are).
  void append(const Particles& other);
  // Removes the particles with keep[i] == 0, preserving the order of the others.
  void compact(const std::vector<std::uint8_t>& keep);
  // Bytes of state per particle (for the benchmark's memory figure).
  std::size_t bytes_per_particle() const {
    return (dim == 3 ? 22 : 17) * sizeof(double) + sizeof(std::int32_t) + sizeof(std::int64_t);
  }
};

}  // namespace grainflow::sph
