// The engine's cells: every pair within the cell size is in each other's stencil, for any Lees-Edwards
// offset inside the interval the tables are built for; membership lists; the size requirement.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "common/errors.hpp"
#include "engines/hard_particle/cell_lattice.hpp"
#include "tests/support/test_random.hpp"

using namespace bagnold;
using namespace bagnold::hard;

namespace {
template <int D>
Vec<D> lengths() {
  Vec<D> L;
  L[0] = 9.3;
  L[1] = 6.1;
  if constexpr (D == 3) L[2] = 5.2;
  return L;
}
} // namespace

TEMPLATE_TEST_CASE_SIG("stencils hold every pair within range, across the sheared boundary", "[hard][cells]",
                       ((int D), D), 2, 3) {
  test::TestRandom rng(301);
  const double range = 1.1;
  const double shear = GENERATE(0.0, 0.8);
  Box<D> box(lengths<D>(), shear, shear == 0.0 ? 0.0 : 1e-3);
  CellLattice<D> lattice(box, range, 0);
  const double w = lattice.width(0);
  int checked = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    // Tables for shift k are valid for the offset anywhere in [k w, (k + 1) w], ends included.
    if (shear != 0.0) {
      const int k = static_cast<int>(rng.uniform() * lattice.cells(0));
      const double f = trial % 10 == 0 ? (trial % 20 == 0 ? 0.0 : 1.0) : rng.uniform();
      box.set_offset((k + f) * w);
      lattice.set_shift(k);
    }
    const Vec<D> xi = rng.in_box<D>(box.lengths());
    Vec<D> xj = xi + range * rng.in_box<D>(Vec<D>::Constant(2.0));
    box.wrap_position(xj);
    if (box.separation(xi, xj).r.norm() >= range) continue;
    ++checked;
    const auto ci = lattice.index(lattice.grid().cell_coordinates(xi));
    const auto cj = lattice.index(lattice.grid().cell_coordinates(xj));
    const auto& s = lattice.stencil(ci);
    REQUIRE(std::is_sorted(s.begin(), s.end()));
    INFO("shear " << shear << " offset " << box.offset() << " xi " << xi.transpose() << " xj " << xj.transpose()
                  << " ci " << ci << " cj " << cj);
    REQUIRE(std::binary_search(s.begin(), s.end(), cj));
    const auto& t = lattice.stencil(cj); // the relation is symmetric
    REQUIRE(std::binary_search(t.begin(), t.end(), ci));
  }
  REQUIRE(checked > 5000);
}

TEST_CASE("cell membership lists and new cells after a move", "[hard][cells]") {
  Box<3> box(Vec<3>::Constant(6.0));
  CellLattice<3> lattice(box, 1.0, 4);
  lattice.insert(0, 5);
  lattice.insert(1, 5);
  lattice.insert(2, 7);
  lattice.remove(0, 5);
  lattice.insert(3, 5);
  std::vector<std::uint32_t> in5;
  lattice.for_each_in_cell(5, [&](std::uint32_t p) { in5.push_back(p); });
  std::sort(in5.begin(), in5.end());
  REQUIRE(in5 == std::vector<std::uint32_t>{1, 3});
  // Moving one cell along x brings one new 3 x 3 slab into view.
  std::vector<std::uint32_t> fresh;
  cells_new_in(lattice.stencil(lattice.index({2, 2, 2})), lattice.stencil(lattice.index({3, 2, 2})), fresh);
  REQUIRE(fresh.size() == 9);
  REQUIRE(lattice.stencil(0).size() == 27);
}

TEMPLATE_TEST_CASE_SIG("an unsheared lattice gathers around a cell exactly what its stored stencil gathers",
                       "[hard][cells]", ((int D), D), 2, 3) {
  // Cells on every face and corner of the lattice (the wrapped neighbours sort differently), with
  // occupancies up to and beyond the first capacity (slots grow), in the order of the stored stencil.
  test::TestRandom rng(302);
  const Box<D> box(lengths<D>());
  CellLattice<D> lattice(box, 1.0, 0);
  for (std::uint32_t p = 0; p < 40 * lattice.cell_count(); ++p)
    if (rng.uniform() < 0.15) lattice.insert(p, static_cast<std::uint32_t>(rng.uniform() * lattice.cell_count()));
  const std::size_t room = lattice.stencil(0).size() * lattice.capacity();
  std::vector<std::uint32_t> stored(room), around(room);
  for (std::uint32_t c = 0; c < lattice.cell_count(); ++c) {
    REQUIRE(lattice.coordinates_of(c) == lattice.coordinates(c));
    REQUIRE(lattice.plain_stencil(lattice.coordinates(c)));
    const std::size_t m = lattice.gather(lattice.stencil(c), stored.data());
    REQUIRE(lattice.gather_around(lattice.coordinates(c), around.data()) == m);
    REQUIRE(std::equal(stored.begin(), stored.begin() + static_cast<std::ptrdiff_t>(m), around.begin()));
  }
}

TEMPLATE_TEST_CASE_SIG("a sheared lattice gathers around its interior cells what their stencils gather",
                       "[hard][cells]", ((int D), D), 2, 3) {
  test::TestRandom rng(303);
  Box<D> box(lengths<D>(), 0.8, 1e-3);
  CellLattice<D> lattice(box, 1.0, 0);
  lattice.set_shift(2);
  for (std::uint32_t p = 0; p < 40 * lattice.cell_count(); ++p)
    if (rng.uniform() < 0.15) lattice.insert(p, static_cast<std::uint32_t>(rng.uniform() * lattice.cell_count()));
  std::vector<std::uint32_t> stored(64 * lattice.capacity()), around(64 * lattice.capacity());
  int interior = 0;
  for (std::uint32_t c = 0; c < lattice.cell_count(); ++c) {
    const auto& xyz = lattice.coordinates_of(c);
    const bool boundary = xyz[1] == 0 || xyz[1] == lattice.cells(1) - 1;
    REQUIRE(lattice.plain_stencil(xyz) == !boundary);
    if (boundary) continue;
    ++interior;
    const std::size_t m = lattice.gather(lattice.stencil(c), stored.data());
    REQUIRE(lattice.gather_around(xyz, around.data()) == m);
    REQUIRE(std::equal(stored.begin(), stored.begin() + static_cast<std::ptrdiff_t>(m), around.begin()));
  }
  REQUIRE(interior > 0);
}

TEST_CASE("too few cells is an input error", "[hard][cells]") {
  REQUIRE_THROWS_AS(CellLattice<3>(Box<3>(Vec<3>::Constant(3.5)), 1.0, 1), InputError);
  REQUIRE_THROWS_WITH(CellLattice<2>(Box<2>(Vec<2>(4.5, 8.0), 1.0), 1.0, 1), Catch::Contains("at least 5 cells"));
  REQUIRE_NOTHROW(CellLattice<2>(Box<2>(Vec<2>(4.5, 8.0)), 1.0, 1));
}

TEMPLATE_TEST_CASE_SIG("a dilute box gets wider cells, about 8 a particle, never fewer than needed", "[hard][cells]",
                       ((int D), D), 2, 3) {
  // 500 particles of diameter 1 at nu = 1e-5: cells of a diameter would number (L / 1)^D.
  const double side = D == 3 ? 2950.0 : 2.0e4;
  const std::size_t n = 500;
  const double shear = GENERATE(0.0, 0.5);
  const Box<D> box(Vec<D>::Constant(side), shear);
  const CellLattice<D> lattice(box, 1.0, n);
  CHECK(static_cast<double>(lattice.cell_count()) <= 8.0 * n);
  CHECK(static_cast<double>(lattice.cell_count()) >= 8.0 * n / std::pow(2.0, D)); // floor per side loses < 2^D
  for (int k = 0; k < D; ++k) CHECK(lattice.width(k) >= 1.0);
  // A dense box keeps cells of the contact size (the cap does not bind).
  const CellLattice<D> dense(Box<D>(Vec<D>::Constant(12.0), shear), 1.0, n);
  CHECK(dense.width(0) == Approx(1.0));
  // A small dilute system keeps the 4 (5 along x under shear) cells per side the engine needs.
  const CellLattice<D> few(Box<D>(Vec<D>::Constant(side)), 1.0, 2);
  for (int k = 0; k < D; ++k) CHECK(few.cells(k) >= 4);
}
