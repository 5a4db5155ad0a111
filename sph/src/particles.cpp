#include "grainflow/sph/particles.h"

#include <cassert>

namespace grainflow::sph {

namespace {

// Calls f on every per-particle array (of each of the particle sets, side by side), so
// that resize/permute/compact/append cannot miss one; the 3-D arrays where the first
// set is 3-D.
template <class F, class First, class... P>
void for_each_array(F&& f, First& p, P&... q) {
  f(p.x, q.x...);
  f(p.y, q.y...);
  f(p.vx, q.vx...);
  f(p.vy, q.vy...);
  f(p.ax, q.ax...);
  f(p.ay, q.ay...);
  f(p.mass, q.mass...);
  f(p.density, q.density...);
  f(p.sxx, q.sxx...);
  f(p.syy, q.syy...);
  f(p.sxy, q.sxy...);
  f(p.szz, q.szz...);
  f(p.plastic_strain, q.plastic_strain...);
  f(p.volumetric_strain, q.volumetric_strain...);
  f(p.volumetric_strain_min, q.volumetric_strain_min...);
  f(p.material, q.material...);
  f(p.id, q.id...);
  if (p.dim == 3) {
    f(p.z, q.z...);
    f(p.vz, q.vz...);
    f(p.az, q.az...);
    f(p.sxz, q.sxz...);
    f(p.syz, q.syz...);
  }
}

}  // namespace

void Particles::resize(std::size_t n) {
  for_each_array([n](auto& a) { a.resize(n, {}); }, *this);
}

void Particles::add(double px, double py, double m, double rho, std::int32_t mat,
                    std::int64_t pid) {
  const std::size_t n = size();
  resize(n + 1);
  x[n] = px;
  y[n] = py;
  mass[n] = m;
  density[n] = rho;
  material[n] = mat;
  id[n] = pid;
}

void Particles::add(double px, double py, double pz, double m, double rho, std::int32_t mat,
                    std::int64_t pid) {
  assert(dim == 3);
  add(px, py, m, rho, mat, pid);
  z.back() = pz;
}

void Particles::permute(const std::vector<std::uint32_t>& order) {
  assert(order.size() == size());
  for_each_array(
      [&order](auto& a) {
        auto old = a;
        for (std::size_t k = 0; k < order.size(); ++k)
          a[k] = old[order[k]];
      },
      *this);
}

void Particles::compact(const std::vector<std::uint8_t>& keep) {
  assert(keep.size() == size());
  for_each_array(
      [&keep](auto& a) {
        std::size_t w = 0;
        for (std::size_t r = 0; r < a.size(); ++r)
          if (keep[r])
            a[w++] = a[r];
        a.resize(w);
      },
      *this);
}

void Particles::append(const Particles& other) {
  assert(other.dim == dim);
  for_each_array([](auto& a, const auto& b) { a.insert(a.end(), b.begin(), b.end()); }, *this,
                 other);
}

}  // namespace grainflow::sph
