// Event prediction against brute-force time stepping: pair collision times (plain and across the
// Lees-Edwards boundary), robustness at contact, cell exits.
#include <catch2/catch.hpp>

#include "engines/hard_particle/collision_operators.hpp"
#include "engines/hard_particle/minimum_image.hpp"
#include "engines/hard_particle/prediction.hpp"
#include "tests/support/test_random.hpp"

using namespace bagnold;
using namespace bagnold::hard;

namespace {
template <int D>
Vec<D> normal_vec(test::TestRandom& rng) {
  Vec<D> v;
  for (int k = 0; k < D; ++k) v[k] = rng.normal();
  return v;
}

template <int D>
Vec<D> cube(double L) {
  return Vec<D>::Constant(L);
}

// First step time at which the minimum-image distance drops below sigma (x advanced exactly,
// the box's offset moved with time), or never within the horizon.
template <int D>
double stepped_collision_time(Box<D> box, const Vec<D>& xi, const Vec<D>& vi, const Vec<D>& xj, const Vec<D>& vj,
                              double sigma, double dt, double horizon) {
  const double offset0 = box.offset();
  for (double t = 0.0; t <= horizon; t += dt) {
    box.set_offset(offset0 + box.image_velocity() * t);
    Vec<D> a = xi + vi * t, b = xj + vj * t;
    if (box.separation(a, b).r.norm() < sigma) return t;
  }
  return never;
}
} // namespace

TEMPLATE_TEST_CASE_SIG("pair collision time matches brute-force stepping", "[hard][prediction]", ((int D), D), 2, 3) {
  test::TestRandom rng(201);
  const Box<D> box(cube<D>(20.0));
  const double dt = 1e-4, sigma = 1.0;
  int hits = 0, misses = 0;
  for (int trial = 0; trial < 600; ++trial) {
    const Vec<D> xi = Vec<D>::Zero();
    const Vec<D> xj = 1.5 * normal_vec<D>(rng).normalized() * rng.uniform(1.0, 2.0);
    const Vec<D> vi = normal_vec<D>(rng), vj = normal_vec<D>(rng);
    const double predicted = pair_collision_time<D>(box, xi, vi, xj, vj, sigma);
    const double stepped = stepped_collision_time<D>(box, xi, vi, xj, vj, sigma, dt, 3.0);
    if (stepped == never) {
      // Either no collision, or one beyond the horizon, or a graze the steps straddled.
      if (predicted != never && predicted < 2.9) {
        const Vec<D> r = (xi + vi * predicted) - (xj + vj * predicted);
        REQUIRE(std::abs(r.norm() - sigma) < 1e-9);
        REQUIRE(std::abs(r.dot(vi - vj)) < 0.05 * r.norm() * (vi - vj).norm()); // grazing
      }
      ++misses;
    } else {
      ++hits;
      REQUIRE(predicted <= stepped);
      REQUIRE(predicted > stepped - dt - 1e-12);
    }
  }
  REQUIRE(hits > 25);
  REQUIRE(misses > 25);
}

TEMPLATE_TEST_CASE_SIG("pair collision time across the Lees-Edwards boundary matches stepping", "[hard][prediction]",
                       ((int D), D), 2, 3) {
  test::TestRandom rng(202);
  const double L = 8.0, dt = 1e-4, sigma = 1.0;
  Box<D> box(cube<D>(L), 0.7);
  int hits = 0;
  for (int trial = 0; trial < 300; ++trial) {
    box.set_offset(rng.uniform(0.0, L));
    // i just below the top wall, j just above the bottom one: they meet through the sheared image.
    Vec<D> xi = rng.in_box<D>(box.lengths()), xj = rng.in_box<D>(box.lengths());
    xi.y() = 0.5 * L - rng.uniform(0.0, 1.0);
    xj.y() = -0.5 * L + rng.uniform(0.0, 1.0);
    // Put j's image above within two diameters of i in x (and z).
    const PairSeparation<D> s = box.separation(xi, xj);
    Vec<D> shift = Vec<D>::Zero();
    shift.x() = s.r.x() - rng.uniform(-1.5, 1.5);
    if constexpr (D == 3) shift.z() = s.r.z() - rng.uniform(-1.5, 1.5);
    xj += shift;
    box.wrap_position(xj);
    const Vec<D> vi = normal_vec<D>(rng), vj = normal_vec<D>(rng);
    if (box.separation(xi, xj).r.norm() <= sigma) continue;
    REQUIRE(box.separation(xi, xj).image_y == 1);
    const double predicted = pair_collision_time<D>(box, xi, vi, xj, vj, sigma);
    // A short horizon: at the shear speeds here (|g| up to ~9) a longer flight could reach another
    // x-image of j, which the engine sees through its cells, not through this pair's prediction.
    const double stepped = stepped_collision_time<D>(box, xi, vi, xj, vj, sigma, dt, 0.3);
    if (stepped == never) {
      if (predicted < 0.29) {
        // Only grazes may slip between steps.
        Box<D> at = box;
        at.set_offset(box.offset() + box.image_velocity() * predicted);
        const Vec<D> r = at.separation(xi + vi * predicted, xj + vj * predicted).r;
        REQUIRE(std::abs(r.norm() - sigma) < 1e-9);
      }
      continue;
    }
    ++hits;
    REQUIRE(predicted <= stepped);
    REQUIRE(predicted > stepped - dt - 1e-12);
  }
  REQUIRE(hits > 20);
}

TEMPLATE_TEST_CASE_SIG("pairs at contact to round-off: approaching collide now, separating never", "[hard][prediction]",
                       ((int D), D), 2, 3) {
  test::TestRandom rng(203);
  for (int trial = 0; trial < 1000; ++trial) {
    const Vec<D> n = normal_vec<D>(rng).normalized();
    const double sigma = rng.uniform(0.5, 1.5);
    const double error = rng.uniform(-4.0, 4.0) * 1e-16 * sigma;
    const Vec<D> r = (sigma + error) * n;
    Vec<D> g = normal_vec<D>(rng);
    if (g.dot(n) > 0) g = -g; // approaching
    const double t = pair_collision_time(r, g, sigma);
    REQUIRE(t >= 0.0);
    REQUIRE(t * std::abs(g.dot(n)) < 1e-14 * sigma); // at most a round-off distance away
    // After the collision (any restitution) the pair separates: no new collision is predicted.
    const double e = rng.uniform(0.01, 1.0);
    const Vec<D> g_after = g + smooth_impulse<D>(n, g, 0.5, e) / 0.5;
    REQUIRE(pair_collision_time(r, g_after, sigma) == never);
  }
  // Far-apart pairs at nearly grazing incidence keep their digits (stable root).
  Vec<D> r = Vec<D>::Zero(), g = Vec<D>::Zero();
  r.x() = 1e6;
  r.y() = 1.0 - 1e-6;
  g.x() = -1.0;
  const double t = pair_collision_time(r, g, 1.0);
  const double exact = 1e6 - std::sqrt(1.0 - (1.0 - 1e-6) * (1.0 - 1e-6));
  REQUIRE(t == Approx(exact).epsilon(1e-14));
  // Receding or stopped pairs never collide.
  REQUIRE(pair_collision_time(r, Vec<D>(-g), 1.0) == never);
  REQUIRE(pair_collision_time(r, Vec<D>(Vec<D>::Zero()), 1.0) == never);
}

TEMPLATE_TEST_CASE_SIG("cell exit time and wall match stepping", "[hard][prediction]", ((int D), D), 2, 3) {
  test::TestRandom rng(204);
  const Vec<D> width = Vec<D>::Constant(1.3);
  const Vec<D> lower = Vec<D>::Constant(-2.0);
  for (int trial = 0; trial < 300; ++trial) {
    Vec<D> x = lower;
    for (int k = 0; k < D; ++k) x[k] += rng.uniform(0.0, width[k]);
    const Vec<D> v = normal_vec<D>(rng);
    const CellExit exit = cell_exit<D>(x, v, lower, width);
    const double dt = 1e-5;
    double t = 0.0;
    int axis = -1, dir = 0;
    for (; axis < 0; t += dt) {
      const Vec<D> y = x + v * t;
      for (int k = 0; k < D && axis < 0; ++k) {
        if (y[k] >= lower[k] + width[k]) axis = k, dir = 1;
        else if (y[k] < lower[k]) axis = k, dir = -1;
      }
    }
    REQUIRE(exit.time <= t);
    REQUIRE(exit.time > t - 2 * dt);
    REQUIRE(exit.axis == axis);
    REQUIRE(exit.direction == dir);
  }
  // Past the wall by round-off: leaves now, not in the past.
  Vec<D> x = lower;
  x[0] -= 1e-17;
  Vec<D> v = Vec<D>::Zero();
  v[0] = -1.0;
  REQUIRE(cell_exit<D>(x, v, lower, width).time == 0.0);
  REQUIRE(cell_exit<D>(lower, Vec<D>(Vec<D>::Zero()), lower, width).time == never);
}

TEMPLATE_TEST_CASE_SIG("the engine's inline minimum image and its division-free filter agree with Box and the root",
                       "[hard][prediction]", ((int D), D), 2, 3) {
  test::TestRandom rng(205);
  Box<D> box(cube<D>(9.0), 0.6);
  MinimumImage<D> image(box);
  for (int trial = 0; trial < 20000; ++trial) {
    if (trial % 100 == 0) {
      box.set_offset(rng.uniform(0.0, 9.0));
      image.set(box);
    }
    // Partners near each other, possibly on opposite sides of the box, positions slightly outside.
    const Vec<D> xi = 1.02 * rng.in_box<D>(box.lengths());
    Vec<D> xj = xi + rng.in_box<D>(Vec<D>::Constant(5.0));
    box.wrap_position(xj);
    xj += 0.01 * rng.in_box<D>(Vec<D>::Constant(1.0));
    const Vec<D> vi = normal_vec<D>(rng), vj = normal_vec<D>(rng);
    Vec<D> r, g;
    const int image_y = image.separation(xi, xj, r);
    image.relative_velocity(vi, vj, image_y, g);
    const PairSeparation<D> s = box.separation(xi, xj);
    REQUIRE(image_y == s.image_y);
    REQUIRE((r - s.r).norm() < 1e-12);
    REQUIRE((g - box.relative_velocity(vi, vj, s.image_y)).norm() < 1e-12);
    // The scalar forms of the candidate loop are the same arithmetic, bit for bit (the engine's event
    // sequence depends on it), here with j's position taken dt after its stored one.
    const double dt = trial % 3 == 0 ? 0.0 : rng.uniform(0.0, 0.01);
    const Vec<D> xj_then = xj - vj * dt;
    Vec<D> r_then, g_then;
    const int image_then = image.separation(xi, xj_then + vj * dt, r_then);
    image.relative_velocity(vi, vj, image_then, g_then);
    const typename MinimumImage<D>::Pair p = image.pair(xi, vi, xj_then, vj, dt);
    for (int a = 0; a < D; ++a) {
      REQUIRE(p.r[a] == r_then[a]);
      REQUIRE(p.g[a] == g_then[a]);
    }
    REQUIRE(p.rg() == r_then.dot(g_then));
    REQUIRE(p.rr() == r_then.squaredNorm());
    REQUIRE(p.gg() == g_then.squaredNorm());
    REQUIRE(image.squared_distance(xi, xj) == r.squaredNorm());
    // Two at once in vector lanes (the engine's screen): each lane bit for bit the scalar result, here with
    // this pair in one lane and its mirror image (j's position and velocity reflected) in the other.
    {
      const Vec<D> xk = 2.0 * xi - xj_then, vk = -vj;
      Lanes xl[D], vl[D];
      for (int a = 0; a < D; ++a) {
        xl[a] = Lanes{xj_then[a], xk[a]};
        vl[a] = Lanes{vj[a], vk[a]};
      }
      const auto lanes = image.pair(xi, vi, xl, vl, Lanes{dt, dt});
      const typename MinimumImage<D>::Pair mirror = image.pair(xi, vi, xk, vk, dt);
      for (int a = 0; a < D; ++a) {
        REQUIRE(lanes.r[a][0] == p.r[a]);
        REQUIRE(lanes.g[a][0] == p.g[a]);
        REQUIRE(lanes.r[a][1] == mirror.r[a]);
        REQUIRE(lanes.g[a][1] == mirror.g[a]);
      }
      REQUIRE(lanes.rg()[0] == p.rg());
      REQUIRE(lanes.rr()[1] == mirror.rr());
      REQUIRE(lanes.gg()[1] == mirror.gg());
      // The roots of both lanes at once: this pair (approaching or not, grazing, at contact) and the same
      // with the relative velocity reversed, each exactly pair_collision_time.
      typename MinimumImage<D>::template PairOf<Lanes> two;
      for (int a = 0; a < D; ++a) {
        two.r[a] = Lanes{p.r[a], p.r[a]};
        two.g[a] = Lanes{p.g[a], -p.g[a]};
      }
      const double sigma_two = trial % 5 == 0 ? std::sqrt(p.rr()) : rng.uniform(0.8, 1.2);
      double tau[2];
      pair_collision_times(two, Lanes{sigma_two, sigma_two}, tau);
      Vec<D> r_one, g_one;
      for (int a = 0; a < D; ++a) {
        r_one[a] = p.r[a];
        g_one[a] = p.g[a];
      }
      REQUIRE(tau[0] == pair_collision_time(r_one, g_one, sigma_two));
      REQUIRE(tau[1] == pair_collision_time(r_one, Vec<D>(-g_one), sigma_two));
      const Lanes d2 = image.squared_distance(xi, xl);
      REQUIRE(d2[0] == image.squared_distance(xi, xj_then));
      REQUIRE(d2[1] == image.squared_distance(xi, xk));
    }
    // The engine skips a candidate unless b < 0 and b^2 > a c: it must never skip a colliding pair
    // (grazes within round-off of the contact distance aside).
    const double sigma = rng.uniform(0.8, 1.2);
    const double b = r.dot(g);
    const bool passes = b < 0.0 && b * b > g.squaredNorm() * (r.squaredNorm() - sigma * sigma);
    if (!passes && pair_collision_time(r, g, sigma) != never) {
      const double t = pair_collision_time(r, g, sigma);
      REQUIRE((r + g * t).norm() == Approx(sigma).epsilon(1e-12)); // only a graze: never an overlap
      REQUIRE(std::abs((r + g * t).dot(g)) < 1e-6 * sigma * g.norm());
    }
  }
  // A particle against itself never collides.
  REQUIRE(pair_collision_time(Vec<D>(Vec<D>::Zero()), Vec<D>(Vec<D>::Zero()), 1.0) == never);
}

TEMPLATE_TEST_CASE_SIG("sphere exit time (neighbour-list shell) matches stepping", "[hard][prediction]", ((int D), D),
                       2, 3) {
  test::TestRandom rng(206);
  for (int trial = 0; trial < 300; ++trial) {
    const double s = rng.uniform(0.05, 0.3);
    const Vec<D> d = s * rng.uniform(0.0, 0.999) * normal_vec<D>(rng).normalized();
    const Vec<D> v = normal_vec<D>(rng);
    const double t = sphere_exit_time(d, v, s);
    const double dt = 1e-6;
    double stepped = 0.0;
    while ((d + v * stepped).norm() < s) stepped += dt;
    REQUIRE(t <= stepped + 1e-12);
    REQUIRE(t > stepped - dt - 1e-12);
  }
  const Vec<D> v = normal_vec<D>(rng);
  REQUIRE(sphere_exit_time(Vec<D>(Vec<D>::Zero()), v, 0.1) == Approx(0.1 / v.norm()));
  REQUIRE(sphere_exit_time(Vec<D>(0.2 * v.normalized()), v, 0.1) == 0.0); // outside: now
  REQUIRE(sphere_exit_time(Vec<D>(Vec<D>::Zero()), Vec<D>(Vec<D>::Zero()), 0.1) == never);
}
