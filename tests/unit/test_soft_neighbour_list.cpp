// The soft engine's Verlet list against brute force: every pair within cutoff + skin under minimum
// image is listed exactly once, sorted by (i, j) with i < j, and its stored shift reproduces the
// minimum-image separation; for any Lees-Edwards offset and in small boxes.
#include <cstdint>
#include <utility>
#include <vector>

#include <catch2/catch.hpp>

#include "engines/soft_particle/neighbour_list.hpp"
#include "tests/support/test_random.hpp"

using namespace bagnold;

namespace {
template <int D>
void check_list(const Vec<D>& L, double offset, std::size_t n, std::uint64_t seed) {
  const double cutoff = 1.0, skin = 0.2, range = cutoff + skin;
  test::TestRandom rng(seed);
  Box<D> box(L, 1.0, offset);
  std::vector<Vec<D>> x(n), v(n, Vec<D>::Zero());
  for (auto& xi : x) xi = rng.in_box<D>(L);
  soft::NeighbourList<D> list(cutoff, skin);
  list.build(box, x, v, 0.0);

  std::vector<std::pair<std::uint32_t, std::uint32_t>> expected;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
      if (box.separation(x[i], x[j]).r.squaredNorm() < range * range)
        expected.emplace_back(static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j));
  std::vector<std::pair<std::uint32_t, std::uint32_t>> listed;
  for (const auto& pair : list.pairs()) {
    listed.emplace_back(pair.i, pair.j());
    const auto sep = box.separation(x[pair.i], x[pair.j()]);
    const Vec<D> r = x[pair.i] - x[pair.j()] - list.image_shift(pair.image());
    REQUIRE((r - sep.r).norm() < 1e-12 * L.norm());
    REQUIRE(pair.image_y() == sep.image_y);
  }
  INFO("offset " << offset << ", n " << n);
  REQUIRE(listed == expected); // the same pairs, in the same (i, j) order
}
} // namespace

TEMPLATE_TEST_CASE_SIG("the soft neighbour list holds exactly the brute-force pairs in (i j) order", "[soft][list]",
                       ((int D), D), 2, 3) {
  Vec<D> L;
  for (int a = 0; a < D; ++a) L[a] = 6.0 + a;
  test::TestRandom offsets(11);
  for (int trial = 0; trial < 8; ++trial) check_list<D>(L, offsets.uniform(0, L[0]), D == 2 ? 40 : 150, 300 + trial);
  // Fewer than three cells along every direction (the stencil searches them whole).
  Vec<D> small = Vec<D>::Constant(2.6);
  for (int trial = 0; trial < 4; ++trial) check_list<D>(small, offsets.uniform(0, small[0]), 20, 400 + trial);
}
