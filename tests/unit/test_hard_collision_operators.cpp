// Collision operators of the hard-particle engine (VALIDATION 7.1): conservation laws, restitution,
// the closed energy-loss formula and Walton's sticking / sliding branches, for disks and spheres.
#include <catch2/catch.hpp>

#include "engines/hard_particle/collision_operators.hpp"
#include "tests/support/test_random.hpp"

using namespace bagnold;
using namespace bagnold::hard;

namespace {

template <int D>
Angular<D> random_spin(test::TestRandom& rng) {
  if constexpr (D == 2) return rng.normal();
  else return Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
}

template <int D>
Vec<D> unit_vector(test::TestRandom& rng) {
  Vec<D> n;
  for (int k = 0; k < D; ++k) n[k] = rng.normal();
  return n.normalized();
}

template <int D>
CollisionBody<D> random_body(test::TestRandom& rng, bool equal) {
  CollisionBody<D> b;
  b.velocity = Vec<D>::Zero();
  for (int k = 0; k < D; ++k) b.velocity[k] = rng.normal();
  b.spin = random_spin<D>(rng);
  b.radius = equal ? 0.5 : rng.uniform(0.3, 0.8);
  b.mass = equal ? 1.0 : rng.uniform(0.5, 2.0);
  b.inertia = inertia_factor<D> * b.mass * b.radius * b.radius;
  return b;
}

template <int D>
CollisionBody<D> apply(CollisionBody<D> b, const Vec<D>& dv, const Angular<D>& dw) {
  b.velocity += dv;
  b.spin += dw;
  return b;
}

// Angular momentum of a body at position x about the origin: m x × v + I w (a scalar in 2D).
template <int D>
Angular<D> angular_momentum(const Vec<D>& x, const CollisionBody<D>& b) {
  return b.mass * cross(x, b.velocity) + b.inertia * b.spin;
}

// An approaching pair: flips the normal if the bodies separate along it.
template <int D>
Vec<D> approaching_normal(test::TestRandom& rng, const CollisionBody<D>& i, const CollisionBody<D>& j) {
  Vec<D> n = unit_vector<D>(rng);
  if ((i.velocity - j.velocity).dot(n) > 0) n = -n;
  return n;
}

} // namespace

TEMPLATE_TEST_CASE_SIG("rough collisions conserve momentum and angular momentum about the contact point",
                       "[hard][operators]", ((int D), D), 2, 3) {
  test::TestRandom rng(101);
  const double e = GENERATE(0.3, 0.8, 1.0);
  const double mu = GENERATE(0.0, 0.2, 1.0);
  const double beta0 = GENERATE(-1.0, 0.0, 0.44, 1.0);
  const CollisionLaw law = CollisionLaw::rough(e, mu, beta0);
  for (int trial = 0; trial < 200; ++trial) {
    const bool equal = trial % 2 == 0;
    const auto bi = random_body<D>(rng, equal);
    const auto bj = random_body<D>(rng, equal);
    const Vec<D> n = approaching_normal<D>(rng, bi, bj);
    const auto out = rough_collision<D>(n, bi, bj, law);
    const auto ai = apply<D>(bi, out.dv_i, out.dw_i);
    const auto aj = apply<D>(bj, out.dv_j, out.dw_j);

    const Vec<D> p_before = bi.mass * bi.velocity + bj.mass * bj.velocity;
    const Vec<D> p_after = ai.mass * ai.velocity + aj.mass * aj.velocity;
    REQUIRE((p_after - p_before).norm() < 1e-12);
    REQUIRE((out.impulse - bi.mass * out.dv_i).norm() < 1e-12);

    // Contact point at the origin: centres at +a_i n and -a_j n.
    const Vec<D> xi = bi.radius * n, xj = -bj.radius * n;
    const Angular<D> L_before = angular_momentum<D>(xi, bi) + angular_momentum<D>(xj, bj);
    const Angular<D> L_after = angular_momentum<D>(xi, ai) + angular_momentum<D>(xj, aj);
    REQUIRE(std::sqrt(angular_norm2(Angular<D>(L_after - L_before))) < 1e-12);
  }
}

TEMPLATE_TEST_CASE_SIG(
    "normal and tangential contact velocities obey Walton's restitutions and the energy-loss formula",
    "[hard][operators]", ((int D), D), 2, 3) {
  test::TestRandom rng(102);
  const double e = GENERATE(0.1, 0.5, 0.9, 1.0);
  const double mu = GENERATE(0.0, 0.1, 0.5);
  const double beta0 = GENERATE(-1.0, 0.3, 1.0);
  const CollisionLaw law = CollisionLaw::rough(e, mu, beta0);
  for (int trial = 0; trial < 200; ++trial) {
    const bool equal = trial % 3 != 0;
    const auto bi = random_body<D>(rng, equal);
    const auto bj = random_body<D>(rng, equal);
    const Vec<D> n = approaching_normal<D>(rng, bi, bj);
    const auto out = rough_collision<D>(n, bi, bj, law);
    const auto ai = apply<D>(bi, out.dv_i, out.dw_i);
    const auto aj = apply<D>(bj, out.dv_j, out.dw_j);

    const Vec<D> g = contact_velocity<D>(n, bi, bj);
    const Vec<D> g_after = contact_velocity<D>(n, ai, aj);
    const Vec<D> gt = g - g.dot(n) * n;
    const Vec<D> gt_after = g_after - g_after.dot(n) * n;
    REQUIRE(g_after.dot(n) == Approx(-e * g.dot(n)).margin(1e-12));
    REQUIRE((gt_after + out.beta * gt).norm() < 1e-12);
    REQUIRE(out.beta <= beta0);
    REQUIRE(out.beta >= -1.0);

    const double loss = kinetic_energy<D>(bi) + kinetic_energy<D>(bj) - kinetic_energy<D>(ai) - kinetic_energy<D>(aj);
    REQUIRE(loss == Approx(out.energy_loss).margin(1e-12));
    REQUIRE(out.energy_loss >= -1e-15);

    // Coulomb: the tangential impulse never exceeds mu times the normal one (equality when sliding).
    const double Jn = std::abs(out.impulse.dot(n));
    const double Jt = (out.impulse - out.impulse.dot(n) * n).norm();
    REQUIRE(Jt <= mu * Jn + 1e-12);
    if (out.sliding) REQUIRE(Jt == Approx(mu * Jn).margin(1e-12));
  }
}

TEMPLATE_TEST_CASE_SIG("Walton's sticking and sliding branches meet at the crossover", "[hard][operators]",
                       ((int D), D), 2, 3) {
  // Equal bodies, no spin, g along -n plus a tangential part: |g_t| / |g_n| = s sets the branch.
  // Crossover where -1 + mu (1 + e)(1 + 1/q) / s = beta0, i.e. s* = mu (1 + e)(1 + 1/q) / (1 + beta0).
  const double e = 0.8, mu = 0.25, beta0 = 0.4, q = inertia_factor<D>;
  const CollisionLaw law = CollisionLaw::rough(e, mu, beta0);
  const double s_star = mu * (1 + e) * (1 + 1 / q) / (1 + beta0);
  Vec<D> n = Vec<D>::Zero();
  n.x() = 1.0;
  Vec<D> t = Vec<D>::Zero();
  t.y() = 1.0;
  auto body = [](const Vec<D>& v) {
    return CollisionBody<D>{v, angular_zero<D>(), 1.0, inertia_factor<D> * 0.25, 0.5};
  };
  auto beta_at = [&](double s) { return rough_collision<D>(n, body(-1.0 * n + s * t), body(Vec<D>::Zero()), law); };
  // Sticking below the crossover: beta = beta0 exactly.
  for (double s : {0.01, 0.5 * s_star, 0.999 * s_star}) {
    const auto out = beta_at(s);
    REQUIRE_FALSE(out.sliding);
    REQUIRE(out.beta == beta0);
  }
  // Sliding above: beta follows the Coulomb line and is continuous at the crossover.
  for (double s : {1.001 * s_star, 2 * s_star, 10 * s_star}) {
    const auto out = beta_at(s);
    REQUIRE(out.sliding);
    REQUIRE(out.beta == Approx(-1 + mu * (1 + e) * (1 + 1 / q) / s).margin(1e-14));
  }
  REQUIRE(beta_at(s_star * (1 + 1e-9)).beta == Approx(beta0).margin(1e-8));
  // Far into sliding the contact velocity is hardly reversed: beta -> -1.
  REQUIRE(beta_at(1e6 * s_star).beta == Approx(-1.0).margin(1e-5));
}

TEMPLATE_TEST_CASE_SIG("elastic limits conserve energy exactly: smooth (beta0 = -1) and perfectly rough (+1)",
                       "[hard][operators]", ((int D), D), 2, 3) {
  test::TestRandom rng(103);
  for (double beta0 : {-1.0, 1.0}) {
    // Perfectly rough spheres must stick (mu large) to reverse g_t without loss.
    const CollisionLaw law = CollisionLaw::rough(1.0, beta0 == 1.0 ? 1e6 : 0.0, beta0);
    for (int trial = 0; trial < 500; ++trial) {
      const auto bi = random_body<D>(rng, trial % 2 == 0);
      const auto bj = random_body<D>(rng, trial % 2 == 0);
      const Vec<D> n = approaching_normal<D>(rng, bi, bj);
      const auto out = rough_collision<D>(n, bi, bj, law);
      const auto ai = apply<D>(bi, out.dv_i, out.dw_i);
      const auto aj = apply<D>(bj, out.dv_j, out.dw_j);
      const double before = kinetic_energy<D>(bi) + kinetic_energy<D>(bj);
      const double after = kinetic_energy<D>(ai) + kinetic_energy<D>(aj);
      REQUIRE(out.energy_loss == 0.0);
      REQUIRE(after == Approx(before).epsilon(1e-14));
    }
  }
}

TEMPLATE_TEST_CASE_SIG(
    "smooth operator: restitution, momentum, energy loss, no spin change, and the TC elastic variant",
    "[hard][operators]", ((int D), D), 2, 3) {
  test::TestRandom rng(104);
  const double e = GENERATE(0.1, 0.7, 0.95, 1.0);
  for (int trial = 0; trial < 300; ++trial) {
    const auto bi = random_body<D>(rng, false);
    const auto bj = random_body<D>(rng, false);
    const Vec<D> n = approaching_normal<D>(rng, bi, bj);
    const auto out = smooth_collision<D>(n, bi, bj, e);
    const auto ai = apply<D>(bi, out.dv_i, out.dw_i);
    const auto aj = apply<D>(bj, out.dv_j, out.dw_j);
    const Vec<D> g = bi.velocity - bj.velocity, g_after = ai.velocity - aj.velocity;
    REQUIRE(g_after.dot(n) == Approx(-e * g.dot(n)).margin(1e-12));
    REQUIRE(((g_after - g_after.dot(n) * n) - (g - g.dot(n) * n)).norm() < 1e-12);
    REQUIRE((bi.mass * out.dv_i + bj.mass * out.dv_j).norm() < 1e-12);
    REQUIRE(angular_norm2(out.dw_i) == 0.0);
    const double loss = kinetic_energy<D>(bi) + kinetic_energy<D>(bj) - kinetic_energy<D>(ai) - kinetic_energy<D>(aj);
    REQUIRE(loss == Approx(out.energy_loss).margin(1e-12));
    // The rough operator with mu = 0 is the smooth one.
    const auto rough = rough_collision<D>(n, bi, bj, CollisionLaw::smooth(e));
    REQUIRE((rough.impulse - out.impulse).norm() < 1e-13);
  }
  // The TC model's elastic law: e = 1, no tangential impulse, nothing dissipated, spins untouched.
  const CollisionLaw elastic = tc_elastic_law();
  for (int trial = 0; trial < 100; ++trial) {
    const auto bi = random_body<D>(rng, true);
    const auto bj = random_body<D>(rng, true);
    const Vec<D> n = approaching_normal<D>(rng, bi, bj);
    const auto out = rough_collision<D>(n, bi, bj, elastic);
    REQUIRE(out.energy_loss == 0.0);
    REQUIRE(angular_norm2(out.dw_i) == Approx(0.0).margin(1e-28));
    const auto ai = apply<D>(bi, out.dv_i, out.dw_i);
    const auto aj = apply<D>(bj, out.dv_j, out.dw_j);
    REQUIRE(kinetic_energy<D>(ai) + kinetic_energy<D>(aj) ==
            Approx(kinetic_energy<D>(bi) + kinetic_energy<D>(bj)).epsilon(1e-14));
  }
}

TEST_CASE("Walton's equal-sphere impulse: J = -m_eff [(1 + e) g_n + (1 + beta) q / (1 + q) g_t]", "[hard][operators]") {
  // The form of VALIDATION 7.1 (as in DynamO's RoughSpheresColl), for equal spheres of mass 1.
  const double e = 0.9, mu = 0.3, beta0 = 0.5, q = 0.4, m_eff = 0.5;
  const CollisionLaw law = CollisionLaw::rough(e, mu, beta0);
  CollisionBody<3> bi{Vec<3>(-1.0, 0.3, 0.2), Eigen::Vector3d(0.5, -1.0, 2.0), 1.0, q * 0.25, 0.5};
  CollisionBody<3> bj{Vec<3>(0.4, -0.1, 0.0), Eigen::Vector3d(-0.2, 0.3, 0.1), 1.0, q * 0.25, 0.5};
  const Vec<3> n(1.0, 0.0, 0.0);
  const auto out = rough_collision<3>(n, bi, bj, law);
  const Vec<3> g = contact_velocity<3>(n, bi, bj);
  const Vec<3> gn = g.dot(n) * n, gt = g - gn;
  const Vec<3> J = -m_eff * ((1 + e) * gn + (1 + out.beta) * q / (1 + q) * gt);
  REQUIRE((out.impulse - J).norm() < 1e-14);
}
