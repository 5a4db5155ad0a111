#include "grainflow/sph/particles.h"

#include <cassert>

namespace grainflow::sph {

namespace {

// Calls f on every per-particle array (of each of the particle sets, side by side), so
// that resize/permute/compact/append cannot miss one.
template <class F, class... P>
void for_each_array(F&& f, P&... p) {
  f(p.x...);
  f(p.y...);
  f(p.vx...);
  f(p.vy...);
  f(p.ax...);
  f(p.ay...);
  f(p.mass...);
  f(p.density...);
  f(p.sxx...);
  f(p.syy...);
  f(p.sxy...);
  f(p.szz...);
  f(p.plastic_strain...);
  f(p.volumetric_strain...);
  f(p.volumetric_strain_min...);
  f(p.material...);
  f(p.id...);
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
  for_each_array([](auto& a, const auto& b) { a.insert(a.end(), b.begin(), b.end()); }, *this,
                 other);
}

}  // namespace grainflow::sph
