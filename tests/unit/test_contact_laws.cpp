#include <algorithm>
#include <cmath>
#include <functional>

#include <catch2/catch.hpp>

#include "common/contact_laws.hpp"
#include "common/errors.hpp"

using namespace bagnold;

namespace {
// The seed's equal-mass forms, written out independently of the reduced-mass code.
double seed_restitution(double K, double C, double m_p) { return std::exp(-pi * C / std::sqrt(2 * m_p * K - C * C)); }
double seed_contact_time(double K, double C, double m_p) { return pi * m_p / std::sqrt(2 * m_p * K - C * C); }

// RK4 of a two-body 1D contact with masses m_i, m_j and relative coordinate; returns {e, t_c}.
struct Impact {
  double restitution, duration;
};
Impact integrate_two_body(double m_i, double m_j, double v, const std::function<double(double, double)>& force,
                          double h) {
  // State: overlap delta and its rate u; delta'' = -F (1/m_i + 1/m_j).
  const double inv_m = 1.0 / m_i + 1.0 / m_j;
  // The contact is on from the first instant (d = 0, approaching), so the dashpot acts at once.
  auto acc = [&](double d, double u) { return d > 0 || (d == 0 && u > 0) ? -force(d, u) * inv_m : 0.0; };
  double d = 0.0, u = v, t = 0.0;
  for (long step = 0; step < 100'000'000; ++step) {
    const double k1d = u, k1u = acc(d, u);
    const double k2d = u + 0.5 * h * k1u, k2u = acc(d + 0.5 * h * k1d, u + 0.5 * h * k1u);
    const double k3d = u + 0.5 * h * k2u, k3u = acc(d + 0.5 * h * k2d, u + 0.5 * h * k2u);
    const double k4d = u + h * k3u, k4u = acc(d + h * k3d, u + h * k3u);
    const double dn = d + h / 6 * (k1d + 2 * k2d + 2 * k3d + k4d);
    const double un = u + h / 6 * (k1u + 2 * k2u + 2 * k3u + k4u);
    if (dn <= 0 && step > 0) {
      const double f = d / (d - dn);
      return {-(u + f * (un - u)) / v, t + f * h};
    }
    d = dn;
    u = un;
    t += h;
  }
  return {NAN, NAN};
}
} // namespace

TEST_CASE("Npb1 and Npb2 and their inverses round trip for equal masses", "[contact_laws]") {
  const double e = GENERATE(0.05, 0.1, 0.3, 0.5, 0.7, 0.9, 0.99, 1.0);
  const double m_p = GENERATE(0.3, 1.0, 7.0);
  const PairMass pair = PairMass::equal(m_p);
  const auto from_k = SpringDashpot::from_stiffness_and_restitution(2e5, e, pair);
  CHECK(from_k.K == 2e5);
  CHECK(from_k.restitution(pair) == Approx(e).epsilon(1e-13));
  CHECK(seed_restitution(from_k.K, from_k.C, m_p) == Approx(e).epsilon(1e-13));
  CHECK(from_k.contact_time(pair) == Approx(seed_contact_time(from_k.K, from_k.C, m_p)).epsilon(1e-13));

  const auto from_tc = SpringDashpot::from_contact_time_and_restitution(3e-3, e, pair);
  CHECK(from_tc.contact_time(pair) == Approx(3e-3).epsilon(1e-13));
  CHECK(seed_contact_time(from_tc.K, from_tc.C, m_p) == Approx(3e-3).epsilon(1e-13));
  CHECK(seed_restitution(from_tc.K, from_tc.C, m_p) == Approx(e).epsilon(1e-13));
}

TEST_CASE("the Silbert et al. parameters give t_c = 4.971e-3 and e = 0.8831", "[contact_laws]") {
  // VALIDATION 8.1: m = 1, K = 2e5, gamma_n = 50 with C = m_eff gamma_n (LAMMPS convention).
  const PairMass pair = PairMass::equal(1.0);
  const auto law = SpringDashpot::from_stiffness_and_damping(2e5, pair.reduced * 50.0, pair);
  CHECK(law.contact_time(pair) == Approx(4.971e-3).epsilon(2e-4));
  CHECK(law.restitution(pair) == Approx(0.8831).epsilon(1e-4));
}

TEST_CASE("unequal masses enter through the reduced mass", "[contact_laws]") {
  const double m_i = 1.0, m_j = 5.0;
  const PairMass pair = PairMass::of(m_i, m_j);
  CHECK(pair.reduced == Approx(5.0 / 6.0));
  CHECK(PairMass::of(2.0, 2.0).reduced == PairMass::equal(2.0).reduced);
  const auto law = SpringDashpot::from_stiffness_and_restitution(1e4, 0.6, pair);
  // Independent: integrate the two bodies' relative motion with their own masses.
  const auto impact = integrate_two_body(
      m_i, m_j, 1.0, [&](double d, double u) { return law.normal_force(d, u); }, 1e-7);
  CHECK(impact.restitution == Approx(0.6).epsilon(1e-6));
  CHECK(impact.duration == Approx(law.contact_time(pair)).epsilon(1e-5));
}

TEST_CASE("the clamped law: realised restitution and contact time of VALIDATION 8.1", "[contact_laws]") {
  struct Row {
    double nominal, t_end_over_tc, realised;
  };
  const Row row = GENERATE(Row{0.5, 0.862, 0.5503}, Row{0.7, 0.928, 0.7182}, Row{0.8, 0.955, 0.8081},
                           Row{0.9, 0.979, 0.9020}, Row{0.95, 0.990, 0.9505}, Row{0.99, 0.998, 0.9900});
  const PairMass pair = PairMass::equal(1.0);
  const auto law = SpringDashpot::from_stiffness_and_restitution(1e5, row.nominal, pair);
  CHECK(law.clamped_contact_time(pair) / law.contact_time(pair) == Approx(row.t_end_over_tc).margin(6e-4));
  CHECK(law.clamped_restitution(pair) == Approx(row.realised).margin(6e-5));
}

TEST_CASE("Hertz: the contact time constant and its v^(-1/5) scaling against direct integration", "[contact_laws]") {
  const auto hertz = HertzLaw::from_material(1e7, 0.3, 1.0);
  REQUIRE(hertz.damping == 0.0);
  const double R = 0.25; // two spheres of radius 0.5
  const PairMass pair = PairMass::equal(0.5);
  double previous = 0.0;
  for (double v : {0.1, 1.0, 10.0}) {
    const double tc = hertz.elastic_contact_time(pair, R, v);
    // Independent: the dimensional two-body equation of motion.
    const double step = tc / 2e5;
    const auto impact = integrate_two_body(
        0.5, 0.5, v, [&](double d, double u) { return hertz.normal_force(d, u, pair, R); }, step);
    INFO("v = " << v);
    CHECK(impact.duration == Approx(tc).epsilon(2e-4));
    CHECK(impact.restitution == Approx(1.0).epsilon(1e-6));
    // The equivalent closed form 2.868 (m_eff^2 / (R* E*^2 v))^(1/5) (VALIDATION 7.3).
    const double E = hertz.effective_modulus;
    CHECK(tc == Approx(2.868 * std::pow(pair.reduced * pair.reduced / (R * E * E * v), 0.2)).epsilon(1e-3));
    if (previous > 0) CHECK(std::log(tc / previous) / std::log(10.0) == Approx(-0.2).margin(1e-9));
    previous = tc;
  }
}

TEST_CASE("Hertz: glass beads of 1 mm at 1 m/s touch for 3.1 us with delta_max/d = 1.1e-3", "[contact_laws]") {
  // VALIDATION 7.3 example: E = 63 GPa, nu = 0.23, rho = 2500 kg/m^3, d = 1 mm.
  const auto glass = HertzLaw::from_material(63e9, 0.23, 1.0);
  const double d = 1e-3, m = 2500 * pi * d * d * d / 6;
  const PairMass pair = PairMass::equal(m);
  CHECK(glass.elastic_contact_time(pair, d / 4, 1.0) == Approx(3.1e-6).epsilon(0.02));
  CHECK(glass.max_overlap(pair, d / 4, 1.0) / d == Approx(1.1e-3).epsilon(0.05));
  CHECK(glass.elastic_contact_time(pair, d / 4, 0.1) == Approx(5.0e-6).epsilon(0.02));
}

TEST_CASE("Hertz damping gives the chosen restitution at every impact speed", "[contact_laws]") {
  const double e = GENERATE(0.3, 0.7, 0.9);
  const auto law = HertzLaw::from_material(1e6, 0.25, e);
  CHECK(law.restitution() == Approx(e).margin(1e-6));
  const double R = 0.25;
  const PairMass pair = PairMass::equal(0.5);
  for (double v : {0.05, 3.0}) {
    const double step = law.elastic_contact_time(pair, R, v) / 1e5;
    const auto impact = integrate_two_body(
        0.5, 0.5, v, [&](double d, double u) { return law.normal_force(d, u, pair, R); }, step);
    INFO("e = " << e << ", v = " << v);
    CHECK(impact.restitution == Approx(e).margin(2e-4));
  }
}

TEST_CASE("Hertz damping is found to the integrator's own precision, and found again at no cost", "[contact_laws]") {
  const double e = GENERATE(0.001, 0.05, 0.5, 0.99);
  const double damping = HertzLaw::damping_for_restitution(e);
  INFO("e = " << e << ", damping " << damping);
  // The bracket's width is 1e-13 of the damping; the restitution then sits on e to round-off of the
  // scaled integration, far below the 1e-6 the engine needs.
  CHECK(integrate_scaled_hertz_impact(damping).restitution == Approx(e).margin(1e-10));
  CHECK(integrate_scaled_hertz_impact(damping * (1 + 1e-6)).restitution < e);
  CHECK(integrate_scaled_hertz_impact(damping * (1 - 1e-6)).restitution > e);
  CHECK(HertzLaw::damping_for_restitution(e) == damping); // the kept answer
}

TEST_CASE("the Hertz law refuses a restitution below what its damping can be found for", "[contact_laws]") {
  CHECK_THROWS_WITH(HertzLaw::from_material(1e6, 0.3, 1e-4),
                    Catch::Contains("material.e = 0.0001 with material.law = hertz: allowed: [0.001, 1]"));
  CHECK_NOTHROW(HertzLaw::from_material(1e6, 0.3, 1e-3));
}

TEST_CASE("Hertz with the force clamped at zero: the realised restitution against direct integration",
          "[contact_laws]") {
  const double e = GENERATE(0.3, 0.7, 0.9);
  const auto law = HertzLaw::from_material(1e6, 0.25, e);
  const double R = 0.25;
  const PairMass pair = PairMass::equal(0.5);
  const double step = law.elastic_contact_time(pair, R, 1.0) / 1e5;
  // Once the clamped force reaches zero the spheres separate freely, so the speed at zero overlap is
  // the speed at the end of the force.
  const auto impact = integrate_two_body(
      0.5, 0.5, 1.0, [&](double d, double u) { return std::max(0.0, law.normal_force(d, u, pair, R)); }, step);
  INFO("e = " << e);
  CHECK(law.restitution(true) == Approx(impact.restitution).margin(2e-4));
  CHECK(law.restitution(true) > e);
}

TEST_CASE("Walton's sticking restitution from the tangential spring (VALIDATION 7.2 table)", "[contact_laws]") {
  struct Row {
    double ks_over_k, beta0;
  };
  const Row row = GENERATE(Row{0.1, 0.284}, Row{0.2, 0.871}, Row{2.0 / 7.0, 1.000}, Row{0.4, 0.839}, Row{0.5, 0.528},
                           Row{1.0, -0.919});
  CHECK(sticking_tangential_restitution(row.ks_over_k, 0.4) == Approx(row.beta0).margin(1.5e-3));
}

TEST_CASE("Walton's tangential restitution: sticking below the crossover, Coulomb sliding above", "[contact_laws]") {
  const auto law = CollisionLaw::rough(0.9, 0.3, 0.4);
  const double q = 0.4;
  // Crossover where -1 + mu (1 + e)(1 + 1/q) g_n / g_t = beta0.
  const double crossover_ratio = 0.3 * 1.9 * 3.5 / 1.4; // g_t / g_n
  CHECK(law.tangential_restitution(1.0, 0.5 * crossover_ratio, q) == Approx(0.4));
  CHECK(law.tangential_restitution(1.0, 2.0 * crossover_ratio, q) == Approx(-1.0 + 1.4 / 2.0));
  CHECK(law.tangential_restitution(1.0, crossover_ratio, q) == Approx(0.4));
  CHECK(CollisionLaw::smooth(0.7).tangential_restitution(1.0, 3.0, q) == Approx(-1.0));
}

TEST_CASE("unphysical contact parameters are rejected with the field, value and range", "[contact_laws][input]") {
  const PairMass pair = PairMass::equal(1.0);
  REQUIRE_THROWS_WITH(SpringDashpot::from_stiffness_and_restitution(1e4, 0.0, pair),
                      Catch::Contains("material.e = 0") && Catch::Contains("(0, 1]"));
  REQUIRE_THROWS_WITH(SpringDashpot::from_stiffness_and_restitution(1e4, 1.2, pair),
                      Catch::Contains("material.e = 1.2"));
  REQUIRE_THROWS_WITH(SpringDashpot::from_stiffness_and_restitution(0.0, 0.5, pair),
                      Catch::Contains("material.K = 0") && Catch::Contains("(0, inf)"));
  REQUIRE_THROWS_WITH(SpringDashpot::from_stiffness_and_restitution(NAN, 0.5, pair),
                      Catch::Contains("material.K = nan"));
  REQUIRE_THROWS_WITH(SpringDashpot::from_contact_time_and_restitution(-1.0, 0.5, pair),
                      Catch::Contains("material.tc = -1"));
  // 2 m_p K <= C^2: m_p = 1, K = 100 -> C must stay below sqrt(200).
  REQUIRE_THROWS_WITH(SpringDashpot::from_stiffness_and_damping(100.0, 15.0, pair),
                      Catch::Contains("material.C = 15") && Catch::Contains("[0, 14.14") &&
                          Catch::Contains("2 m_p K <= C^2"));
  REQUIRE_THROWS_WITH(TangentialSpring::from_ratio(1.0, 0.3, -0.1), Catch::Contains("material.mu = -0.1"));
  REQUIRE_THROWS_WITH(TangentialSpring::from_ratio(1.0, -0.3, 0.1), Catch::Contains("material.ks_over_k = -0.3"));
  REQUIRE_THROWS_WITH(CollisionLaw::rough(0.9, 0.1, 1.5),
                      Catch::Contains("material.beta0 = 1.5") && Catch::Contains("[-1, 1]"));
  REQUIRE_THROWS_WITH(HertzLaw::from_material(1e9, 0.5, 0.9),
                      Catch::Contains("material.poisson_ratio = 0.5") && Catch::Contains("(-1, 0.5)"));
  REQUIRE_THROWS_WITH(HertzLaw::from_material(-1e9, 0.2, 0.9),
                      Catch::Contains("material.youngs_modulus = -1000000000"));
  REQUIRE_THROWS_WITH(PairMass::equal(0.0), Catch::Contains("particle mass = 0"));
}
