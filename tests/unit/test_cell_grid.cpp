#include <set>
#include <utility>
#include <vector>

#include <catch2/catch.hpp>

#include "common/cell_grid.hpp"
#include "common/errors.hpp"
#include "tests/support/test_random.hpp"

using namespace bagnold;

namespace {
using PairSet = std::set<std::pair<std::size_t, std::size_t>>;

template <int D>
PairSet brute_force_pairs(const Box<D>& box, const std::vector<Vec<D>>& x, double range) {
  PairSet pairs;
  for (std::size_t i = 0; i < x.size(); ++i)
    for (std::size_t j = i + 1; j < x.size(); ++j)
      if (box.separation(x[i], x[j]).r.norm() < range) pairs.emplace(i, j);
  return pairs;
}

// width: the cells' least size (0: the range itself).
template <int D>
void check_grid(const Vec<D>& L, double offset, std::size_t n, std::uint64_t seed, double width = 0.0) {
  const double range = 1.0;
  test::TestRandom rng(seed);
  Box<D> box(L, 1.0, offset);
  std::vector<Vec<D>> x(n);
  for (auto& xi : x) xi = rng.in_box<D>(L);

  CellGrid<D> grid(box, width > 0.0 ? width : range);
  grid.build(box, x);
  PairSet found;
  std::size_t yielded = 0;
  grid.for_each_pair([&](std::size_t i, std::size_t j) {
    REQUIRE(i < j);
    ++yielded;
    if (box.separation(x[i], x[j]).r.norm() < range) found.emplace(i, j);
  });
  const PairSet expected = brute_force_pairs(box, x, range);
  INFO("cells " << grid.cells_per_side()[0] << " x " << grid.cells_per_side()[1] << ", offset " << offset);
  REQUIRE(found == expected);

  // No pair is yielded twice: count all yielded pairs as a set.
  PairSet all;
  grid.for_each_pair([&](std::size_t i, std::size_t j) { all.emplace(i, j); });
  REQUIRE(all.size() == yielded);

  // Per-point candidates include every partner in range.
  for (std::size_t i = 0; i < n; i += 7) {
    std::set<std::size_t> candidates;
    grid.for_each_candidate(x[i], [&](std::size_t j) { candidates.insert(j); });
    for (std::size_t j = 0; j < n; ++j)
      if (j != i && box.separation(x[i], x[j]).r.norm() < range) REQUIRE(candidates.count(j) == 1);
  }
}
} // namespace

TEMPLATE_TEST_CASE_SIG("cell grid finds exactly the brute-force pairs for any Lees-Edwards offset", "[cell_grid]",
                       ((int D), D), 2, 3) {
  test::TestRandom offsets(5);
  Vec<D> L;
  L[0] = 9.3;
  L[1] = 8.7;
  if constexpr (D == 3) L[2] = 5.5;
  const std::size_t n = D == 2 ? 400 : 600;
  for (int trial = 0; trial < 12; ++trial) check_grid<D>(L, offsets.uniform(0, L[0]), n, 100 + trial);
  check_grid<D>(L, 0.0, n, 99);
}

TEMPLATE_TEST_CASE_SIG("cell grid works in small boxes with fewer than three cells per side", "[cell_grid]",
                       ((int D), D), 2, 3) {
  test::TestRandom offsets(6);
  for (double a : {2.0, 2.5, 3.4}) {
    for (double b : {2.0, 2.9, 4.1}) {
      Vec<D> L = Vec<D>::Constant(a);
      L[1] = b;
      for (int trial = 0; trial < 4; ++trial) check_grid<D>(L, offsets.uniform(0, a), 60, 200 + trial);
    }
  }
}

TEST_CASE("cell grid rejects an interaction range above half the box", "[cell_grid][input]") {
  Box<2> box(Vec<2>(3.0, 1.5));
  REQUIRE_THROWS_WITH(CellGrid<2>(box, 1.0), Catch::Contains("exceeds half the box length 1.5 in direction y"));
  REQUIRE_THROWS_WITH(CellGrid<2>(box, -1.0), Catch::Contains("cell_grid.min_cell_size = -1"));
}

TEMPLATE_TEST_CASE_SIG("a dilute box gets wider cells, about 8 a particle, and still every pair in range",
                       "[cell_grid]", ((int D), D), 2, 3) {
  const std::size_t n = 600;
  // nu of about 0.01: cells of the range would be some 45 (3D) a particle.
  const Vec<D> L = Vec<D>::Constant(D == 3 ? 30.0 : 200.0);
  const Box<D> box(L);
  const double width = CellGrid<D>::dilute_width(box, 1.0, n);
  CHECK(width > 1.0);
  const CellGrid<D> grid(box, width);
  CHECK(static_cast<double>(grid.cell_count()) <= 8.0 * n);
  test::TestRandom offsets(6);
  for (int trial = 0; trial < 4; ++trial) check_grid<D>(L, offsets.uniform(0, L[0]), n, 200 + trial, width);
  // A dense box keeps cells of the range.
  CHECK(CellGrid<D>::dilute_width(Box<D>(Vec<D>::Constant(10.0)), 1.0, n) == 1.0);
}
