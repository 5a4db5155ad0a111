// Verlet candidate rows hold exactly the pairs a brute-force search finds, in index
// order, in 2-D and 3-D; CandidateOrigin calls them stale exactly when the displacements
// since they were built may add up to the skin.
#include <Eigen/Core>
#include <catch2/catch.hpp>
#include <cstdint>
#include <random>
#include <vector>

#include "grainflow/sph/cell_list.h"
#include "grainflow/sph/particles.h"
#include "grainflow/sph/verlet.h"

using namespace grainflow::sph;

namespace {

// The points j within `radius` of query point i, by brute force, in index order.
std::vector<std::uint32_t> brute_force(std::size_t i, const std::vector<std::vector<double>>& q,
                                       const std::vector<std::vector<double>>& p, double radius) {
  std::vector<std::uint32_t> out;
  for (std::size_t j = 0; j < p[0].size(); ++j) {
    double r2 = 0.0;
    for (std::size_t d = 0; d < q.size(); ++d)
      r2 += (q[d][i] - p[d][j]) * (q[d][i] - p[d][j]);
    if (r2 < radius * radius)
      out.push_back(static_cast<std::uint32_t>(j));
  }
  return out;
}

std::vector<std::vector<double>> scatter(std::size_t dims, std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 0.1);
  std::vector<std::vector<double>> x(dims, std::vector<double>(n));
  for (auto& axis : x)
    for (double& v : axis)
      v = u(rng);
  return x;
}

std::vector<std::uint32_t> row_of(const CandidateRows& rows, std::size_t i) {
  return {rows.row(i), rows.row(i) + rows.size(i)};
}

}  // namespace

TEST_CASE("2-D candidate rows equal brute force", "[sph][verlet]") {
  const std::size_t n = 2000, nw = 300;
  const auto x = scatter(2, n, 7), w = scatter(2, nw, 8);
  const double radius = 0.006;
  CellList cells, wall_cells;
  cells.build(x[0].data(), x[1].data(), n, radius);
  wall_cells.build(w[0].data(), w[1].data(), nw, radius);
  // Every third wall point belongs to a wall that is gone.
  std::vector<std::uint8_t> keep(nw);
  for (std::size_t k = 0; k < nw; ++k)
    keep[k] = k % 3 != 0;
  CandidateRows own, walls, points;
  own.build(cells, radius, n, x[0].data(), x[1].data(), x[0].data(), x[1].data(), true);
  walls.build(wall_cells, radius, n, x[0].data(), x[1].data(), w[0].data(), w[1].data(), false,
              keep.data());
  points.build(cells, radius, nw, w[0].data(), w[1].data(), x[0].data(), x[1].data());
  std::size_t pairs = 0, wall_pairs = 0;
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<std::uint32_t> expected;
    for (std::uint32_t j : brute_force(i, x, x, radius))
      if (j != i)
        expected.push_back(j);
    REQUIRE(row_of(own, i) == expected);
    pairs += expected.size();
    std::vector<std::uint32_t> expected_walls;
    for (std::uint32_t k : brute_force(i, x, w, radius))
      if (keep[k])
        expected_walls.push_back(k);
    REQUIRE(row_of(walls, i) == expected_walls);
    wall_pairs += expected_walls.size();
  }
  for (std::size_t k = 0; k < nw; ++k)
    REQUIRE(row_of(points, k) == brute_force(k, w, x, radius));
  // Not vacuous: about π r² n / area = 22 neighbours per point, 3 wall points.
  CHECK(pairs > 15 * n);
  CHECK(wall_pairs > n);
  CHECK(own.offset.back() == pairs);
}

TEST_CASE("3-D candidate rows equal brute force", "[sph][verlet]") {
  const std::size_t n = 3000;
  const auto x = scatter(3, n, 11);
  const double radius = 0.012;
  CellList3 cells;
  cells.build(x[0].data(), x[1].data(), x[2].data(), n, radius, 2);
  CandidateRows rows;
  rows.build(cells, radius, n, x[0].data(), x[1].data(), x[2].data(), x[0].data(), x[1].data(),
             x[2].data());
  std::size_t pairs = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const auto expected = brute_force(i, x, x, radius);  // itself included
    REQUIRE(row_of(rows, i) == expected);
    pairs += expected.size();
  }
  CHECK(pairs > 12 * n);  // about 4π r³ n / 3 / volume = 21.7 per point, fewer at the faces
}

TEST_CASE("candidate rows go stale when the displacements may reach the skin", "[sph][verlet]") {
  Particles p;
  for (int k = 0; k < 4; ++k)
    p.add(0.01 * k, 0.0, 1.0, 1000.0, 0, k);
  const double skin = 0.001;
  std::vector<Eigen::Vector2d> wall{Eigen::Vector2d::Zero()};
  CandidateOrigin<2> origin;
  CHECK(origin.stale(p, wall, skin));  // never built
  origin.record(p, wall);
  CHECK_FALSE(origin.stale(p, wall, skin));
  CHECK(origin.stale(p, wall, 0.0));  // no skin: every step
  // Two particles moving 0.49 skin each towards each other cannot yet meet unseen.
  p.x[1] += 0.49 * skin;
  CHECK_FALSE(origin.stale(p, wall, skin));
  p.x[1] += 0.02 * skin;  // 0.51: two such displacements exceed the skin
  CHECK(origin.stale(p, wall, skin));
  origin.record(p, wall);
  CHECK_FALSE(origin.stale(p, wall, skin));
  // A wall moving 0.7 skin and a particle 0.3 skin: 0.3 + max(0.3, 0.7) = 1.0 skin.
  p.y[2] += 0.3 * skin;
  wall[0].x() += 0.69 * skin;
  CHECK_FALSE(origin.stale(p, wall, skin));
  wall[0].x() += 0.02 * skin;
  CHECK(origin.stale(p, wall, skin));
  origin.record(p, wall);
  origin.invalidate();  // a re-sort or an outlet's removal
  CHECK(origin.stale(p, wall, skin));
  // Particles removed since: the rows no longer fit.
  origin.record(p, wall);
  std::vector<std::uint8_t> keep{1, 0, 1, 1};
  p.compact(keep);
  CHECK(origin.stale(p, wall, skin));
}
