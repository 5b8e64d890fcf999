#include <catch2/catch.hpp>

#include "common/box.hpp"
#include "common/errors.hpp"
#include "tests/support/test_random.hpp"

using namespace bagnold;

namespace {
template <int D>
Vec<D> lengths_for_test() {
  Vec<D> L;
  L[0] = 7.3;
  L[1] = 5.1;
  if constexpr (D == 3) L[2] = 6.2;
  return L;
}
} // namespace

TEMPLATE_TEST_CASE_SIG("wrap keeps the physical image: peculiar velocity is unchanged", "[box]", ((int D), D), 2, 3) {
  test::TestRandom rng(11);
  Box<D> box(lengths_for_test<D>(), 1.7);
  for (int trial = 0; trial < 2000; ++trial) {
    box.set_offset(rng.uniform(0, 3 * box.length(0)));
    Vec<D> x = 3.0 * rng.in_box<D>(box.lengths());
    Vec<D> v = rng.in_box<D>(box.lengths());
    const Vec<D> c_before = box.peculiar_velocity(x, v);
    const Vec<D> x_before = x;
    const int crossed = box.wrap(x, v);
    REQUIRE(box.contains(x));
    // C = v - shear_rate y e_x is a property of the particle, not of the image it is drawn in.
    REQUIRE((box.peculiar_velocity(x, v) - c_before).norm() < 1e-9);
    // The wrapped point is the image of the original that `crossed` boxes down: x shifted by the offset.
    Vec<D> back = x;
    back.y() += crossed * box.length(1);
    back.x() += crossed * box.offset();
    const auto sep = box.separation(back, x_before);
    REQUIRE(sep.r.norm() < 1e-9);
  }
}

TEMPLATE_TEST_CASE_SIG("minimum image across the sheared boundary matches a brute-force image search", "[box]",
                       ((int D), D), 2, 3) {
  test::TestRandom rng(12);
  Box<D> box(lengths_for_test<D>(), 0.9);
  const double half_min = 0.5 * box.lengths().minCoeff();
  int checked = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    box.set_offset(rng.uniform(0, box.length(0)));
    const Vec<D> xi = rng.in_box<D>(box.lengths());
    const Vec<D> xj = rng.in_box<D>(box.lengths());
    const Vec<D> vi = rng.in_box<D>(box.lengths());
    const Vec<D> vj = rng.in_box<D>(box.lengths());
    // Brute force: every image of j within two boxes in each direction.
    double best = INFINITY;
    Vec<D> best_r = Vec<D>::Zero();
    Vec<D> best_g = Vec<D>::Zero();
    const int zr = D == 3 ? 2 : 0;
    for (int b = -2; b <= 2; ++b)
      for (int a = -3; a <= 3; ++a)
        for (int c = -zr; c <= zr; ++c) {
          Vec<D> image = xj;
          image.x() += a * box.length(0) + b * box.offset();
          image.y() += b * box.length(1);
          if constexpr (D == 3) image.z() += c * box.length(2);
          const Vec<D> r = xi - image;
          if (r.norm() < best) {
            best = r.norm();
            best_r = r;
            Vec<D> vimage = vj;
            vimage.x() += b * box.image_velocity();
            best_g = vi - vimage;
          }
        }
    if (best >= half_min) continue; // minimum image is only promised below half a box
    ++checked;
    const auto sep = box.separation(xi, xj);
    REQUIRE((sep.r - best_r).norm() < 1e-12);
    REQUIRE((box.relative_velocity(vi, vj, sep.image_y) - best_g).norm() < 1e-12);
  }
  REQUIRE(checked > 500);
}

TEST_CASE("the Lees-Edwards offset advances as shear_rate * L_y * t modulo L_x", "[box]") {
  Box<3> box(Vec<3>(4.0, 2.0, 3.0), 0.5);
  box.advance_offset(3.0); // 0.5 * 2 * 3 = 3
  REQUIRE(box.offset() == Approx(3.0));
  box.advance_offset(2.5); // 3 + 2.5 = 5.5 -> 1.5
  REQUIRE(box.offset() == Approx(1.5));
  Box<3> restored(box.lengths(), box.shear_rate(), box.offset());
  REQUIRE(restored.offset() == box.offset());
}

TEST_CASE("a box with a non-positive or non-finite length is rejected with the field named", "[box][input]") {
  REQUIRE_THROWS_WITH(Box<2>(Vec<2>(1.0, 0.0)), Catch::Contains("box.Ly = 0") && Catch::Contains("(0, inf)"));
  REQUIRE_THROWS_WITH(Box<3>(Vec<3>(NAN, 1.0, 1.0)), Catch::Contains("box.Lx = nan"));
  REQUIRE_THROWS_AS(Box<3>(Vec<3>(1.0, 1.0, 1.0), INFINITY), InputError);
}

TEMPLATE_TEST_CASE_SIG("wrap at the box edges, to the last bit, keeps the particle inside and its image", "[box]",
                       ((int D), D), 2, 3) {
  // Positions within a few ulp of +-L/2 are where round-off decides the side; the event-driven
  // engine puts particles exactly there at every boundary crossing.
  Vec<D> L;
  L[0] = 6.36;
  L[1] = 6.066881612090306;
  if constexpr (D == 3) L[2] = 5.0;
  Box<D> box(L, 1.0, 2.0);
  for (int k = 0; k < D; ++k)
    for (double edge : {-0.5 * L[k], 0.5 * L[k], -1.5 * L[k], 1.5 * L[k]})
      for (int ulps = -3; ulps <= 3; ++ulps) {
        Vec<D> x = Vec<D>::Constant(0.1);
        double value = edge;
        for (int u = 0; u < std::abs(ulps); ++u) value = std::nextafter(value, ulps > 0 ? INFINITY : -INFINITY);
        x[k] = value;
        Vec<D> v = Vec<D>::Constant(0.3);
        const Vec<D> c_before = box.peculiar_velocity(x, v);
        const Vec<D> x_before = x;
        box.wrap(x, v);
        INFO("direction " << k << ", edge " << edge << ", " << ulps << " ulp");
        REQUIRE(box.contains(x));
        REQUIRE((box.peculiar_velocity(x, v) - c_before).norm() < 1e-9);
        REQUIRE(box.separation(x, x_before).r.norm() < 1e-9);
      }
}
