// The cell-linked list finds exactly the pairs a brute-force search finds.
#include <algorithm>
#include <catch2/catch.hpp>
#include <random>
#include <vector>

#include "grainflow/sph/cell_list.h"

using grainflow::sph::CellList;

TEST_CASE("cell list neighbours equal brute force", "[sph][cell_list]") {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> ux(-0.3, 0.5), uy(0.0, 0.2);
  const std::size_t n = 3000;
  std::vector<double> x(n), y(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = ux(rng);
    y[i] = uy(rng);
  }
  const double radius = 0.012;
  CellList cells;
  cells.build(x.data(), y.data(), n, radius);
  std::size_t pairs = 0;
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<std::uint32_t> found, expected;
    cells.for_each_candidate(x[i], y[i], [&](std::uint32_t j) {
      const double dx = x[i] - x[j], dy = y[i] - y[j];
      if (dx * dx + dy * dy < radius * radius)
        found.push_back(j);
    });
    for (std::size_t j = 0; j < n; ++j) {
      const double dx = x[i] - x[j], dy = y[i] - y[j];
      if (dx * dx + dy * dy < radius * radius)
        expected.push_back(static_cast<std::uint32_t>(j));
    }
    std::sort(found.begin(), found.end());
    REQUIRE(found == expected);
    pairs += found.size();
  }
  CHECK(pairs > 3 * n);  // the test is not vacuous: points do have neighbours

  // Queries from outside the bounding box see only what is within reach.
  std::size_t outside = 0;
  cells.for_each_candidate(10.0, 10.0, [&](std::uint32_t) { ++outside; });
  CHECK(outside == 0);

  // order() is a permutation.
  std::vector<std::uint32_t> order = cells.order();
  std::sort(order.begin(), order.end());
  for (std::size_t i = 0; i < n; ++i)
    REQUIRE(order[i] == i);
}

// Finer cells (span 2: cells of radius/2, 5 × 5 × 5 visited) see every point within the
// radius, as cells of the radius do; a grid that would far outnumber the points falls
// back to span 1 and still sees them.
TEST_CASE("3-D cell list with finer cells finds the same neighbours", "[sph][cell_list]") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 0.1);
  const std::size_t n = 4000;
  std::vector<double> x(n), y(n), z(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = u(rng);
    y[i] = u(rng);
    z[i] = u(rng);
  }
  x[0] = 50.0;  // one stray point: the fine grid of the whole box would be far too large
  const double radius = 0.011;
  for (bool stray : {false, true}) {
    const std::size_t first = stray ? 0 : 1;
    grainflow::sph::CellList3 coarse, fine;
    coarse.build(x.data() + first, y.data() + first, z.data() + first, n - first, radius);
    fine.build(x.data() + first, y.data() + first, z.data() + first, n - first, radius, 2);
    std::size_t pairs = 0, visited_coarse = 0, visited_fine = 0;
    for (std::size_t i = first; i < n; ++i) {
      auto within = [&](grainflow::sph::CellList3& cells, std::size_t& visited) {
        std::vector<std::uint32_t> found;
        cells.for_each_candidate(x[i], y[i], z[i], [&](std::uint32_t j) {
          ++visited;
          const std::size_t k = j + first;
          const double dx = x[i] - x[k], dy = y[i] - y[k], dz = z[i] - z[k];
          if (dx * dx + dy * dy + dz * dz < radius * radius)
            found.push_back(j);
        });
        std::sort(found.begin(), found.end());
        return found;
      };
      const std::vector<std::uint32_t> a = within(coarse, visited_coarse);
      REQUIRE(a == within(fine, visited_fine));
      pairs += a.size();
    }
    CHECK(pairs > 3 * n);
    if (stray)
      CHECK(visited_fine == visited_coarse);  // span 1 kept
    else
      CHECK(static_cast<double>(visited_fine) < 0.75 * static_cast<double>(visited_coarse));
  }
}
