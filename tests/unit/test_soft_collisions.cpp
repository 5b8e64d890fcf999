// Binary collisions through the soft engine's own contact loop and integrator.
#include <algorithm>
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include "common/errors.hpp"
#include "engines/soft_particle/pair_collision.hpp"

using namespace bagnold;
using soft::PairCollisionSetup;
using soft::simulate_pair_collision;

namespace {
Material linear(double e, int dimension = 3, double mu = 0.0, double ks_over_k = 2.0 / 7.0, bool clamp = false) {
  MaterialInput in;
  in.dimension = dimension;
  in.restitution = e;
  in.stiffness = 1e5;
  in.shear_rate = 0.0;
  in.friction = mu;
  in.ks_over_k = ks_over_k;
  in.clamp_attraction = clamp;
  return Material(in);
}

soft::PairCollisionResult head_on(const Material& m, double dt_fraction, double phase) {
  PairCollisionSetup s;
  s.dt_fraction = dt_fraction;
  s.phase = phase;
  s.dimension = m.dimension();
  return simulate_pair_collision(m, s);
}

struct PhaseSweep {
  double worst, mean, rms;
};
// Restitution error over `phases` contact phases spread evenly within a step.
PhaseSweep sweep(const Material& m, double dt_fraction, int phases) {
  PhaseSweep s{0.0, 0.0, 0.0};
  for (int k = 0; k < phases; ++k) {
    const double x = head_on(m, dt_fraction, (k + 0.5) / phases).restitution_measured - m.realised_restitution();
    s.worst = std::max(s.worst, std::abs(x));
    s.mean += x / phases;
    s.rms += x * x / phases;
  }
  s.rms = std::sqrt(s.rms);
  return s;
}
} // namespace

TEST_CASE("soft engine: head-on collisions at dt = t_c/1000 meet Npb1 and Npb2 to 1e-3 at any phase",
          "[soft][collide]") {
  const double e = GENERATE(0.1, 0.3, 0.5, 0.7, 0.9, 0.99);
  const int dimension = GENERATE(2, 3);
  const Material m = linear(e, dimension);
  for (double phase : {0.0, 0.25, 0.5, 0.75, 0.999}) {
    const auto r = head_on(m, 1e-3, phase);
    INFO("e = " << e << ", D = " << dimension << ", phase = " << phase);
    CHECK(std::abs(r.restitution_measured - e) < 1e-3);
    CHECK(std::abs(r.contact_time_measured / r.contact_time_predicted - 1.0) < 1e-3);
    CHECK(r.angular_momentum_error < 1e-12);
  }
}

TEST_CASE("soft engine: one collision converges at first order, the phase average at second", "[soft][collide]") {
  // The force switches on and off inside a step: for a window of contact phases (whose width
  // shrinks with dt) one collision is off at O(dt). Averaged over phases the error is O(dt^2);
  // measured |mean| / (dt/t_c)^2 stays below 0.2 for e in 0.1 ... 0.99 (docs/collide.md).
  for (double e : {0.3, 0.7, 0.9}) {
    const Material m = linear(e);
    const std::vector<double> fractions{1.0 / 50, 1.0 / 100, 1.0 / 200};
    std::vector<PhaseSweep> s;
    s.reserve(fractions.size());
    for (double f : fractions) s.push_back(sweep(m, f, static_cast<int>(8 / f)));
    for (std::size_t k = 0; k < s.size(); ++k) {
      INFO("e = " << e << ", dt = t_c * " << fractions[k] << ": mean " << s[k].mean);
      CHECK(std::abs(s[k].mean) < 0.25 * fractions[k] * fractions[k]);
      if (k + 1 == s.size()) continue;
      const double order_worst = std::log2(s[k].worst / s[k + 1].worst);
      INFO("order of the worst phase " << order_worst);
      CHECK(order_worst == Approx(1.0).margin(0.1));
    }
  }
}

TEST_CASE("soft engine: many collisions at the default dt average to the formula", "[soft][collide]") {
  // At dt = t_c/50 single collisions scatter by up to ~1.5e-2 in e (rms ~1e-3); their mean over
  // contact phases is more than ten times closer to Npb1.
  for (double e : {0.1, 0.3, 0.5, 0.7, 0.9}) {
    const auto s = sweep(linear(e), 0.02, 400);
    INFO("e = " << e << ": worst " << s.worst << ", mean " << s.mean << ", rms " << s.rms);
    CHECK(s.worst < 0.02);
    CHECK(std::abs(s.mean) < 1e-4);
    CHECK(std::abs(s.mean) < 0.1 * s.rms);
  }
}

TEST_CASE("soft engine: the clamped law reproduces the realised-restitution table", "[soft][collide]") {
  const std::vector<std::pair<double, double>> table{{0.5, 0.5503}, {0.7, 0.7182},  {0.8, 0.8081},
                                                     {0.9, 0.9020}, {0.95, 0.9505}, {0.99, 0.9900}};
  for (auto [nominal, realised] : table) {
    const Material m = linear(nominal, 3, 0.0, 2.0 / 7.0, true);
    const auto r = head_on(m, 1e-3, 0.37);
    INFO("nominal e = " << nominal);
    CHECK(r.restitution_predicted == Approx(realised).margin(1e-4));
    CHECK(r.restitution_measured == Approx(realised).margin(1e-3));
    // The overlap outlasts the force by C/K (it had been compared with the force's time: 15 % off at
    // e = 0.5 whatever the step).
    const SpringDashpot& law = m.normal_law();
    CHECK(r.contact_time_predicted ==
          Approx(law.clamped_contact_time(m.reference_pair()) + law.C / law.K).epsilon(1e-12));
    CHECK(r.contact_time_measured == Approx(r.contact_time_predicted).epsilon(2e-3));
  }
}

TEST_CASE("soft engine: Hertz contact time scales as v^(-1/5) with the constant 2.9432", "[soft][collide]") {
  MaterialInput in;
  in.restitution = 1.0;
  in.law = ContactLawKind::hertz;
  in.youngs_modulus = 1e6;
  in.poisson_ratio = 0.3;
  in.shear_rate = 0.0;
  const Material m(in);
  std::vector<double> durations;
  const std::vector<double> speeds{0.1, 1.0, 10.0};
  for (double v : speeds) {
    PairCollisionSetup s;
    s.approach_speed = v;
    s.dt_fraction = 1e-3;
    s.phase = 0.4;
    const auto r = simulate_pair_collision(m, s);
    INFO("v = " << v);
    // Predicted: 2.9432 delta_max / v (VALIDATION 7.3), evaluated by HertzLaw.
    CHECK(r.contact_time_measured == Approx(r.contact_time_predicted).epsilon(1e-3));
    CHECK(r.restitution_measured == Approx(1.0).margin(1e-3));
    durations.push_back(r.contact_time_measured);
  }
  for (std::size_t k = 0; k + 1 < speeds.size(); ++k)
    CHECK(std::log(durations[k + 1] / durations[k]) / std::log(speeds[k + 1] / speeds[k]) == Approx(-0.2).margin(2e-3));
}

TEST_CASE("soft engine: Hertz damping gives the chosen restitution at any impact speed", "[soft][collide]") {
  MaterialInput in;
  in.restitution = 0.7;
  in.law = ContactLawKind::hertz;
  in.youngs_modulus = 1e6;
  in.poisson_ratio = 0.3;
  in.shear_rate = 0.0;
  const Material m(in);
  for (double v : {0.1, 3.0}) {
    PairCollisionSetup s;
    s.approach_speed = v;
    s.dt_fraction = 1e-3;
    s.phase = 0.4;
    CHECK(simulate_pair_collision(m, s).restitution_measured == Approx(0.7).margin(2e-3));
  }
}

TEST_CASE("soft engine: a sticking contact gives Walton's beta0 = -cos(pi sqrt(3.5 Ks/K))", "[soft][collide]") {
  // Undamped and with friction high enough that the contact never slides (VALIDATION 7.2 table).
  struct Row {
    double ks_over_k, beta0;
  };
  const Row row = GENERATE(Row{0.1, 0.284}, Row{0.2, 0.871}, Row{2.0 / 7.0, 1.000}, Row{0.4, 0.839}, Row{0.5, 0.528});
  const Material m = linear(1.0, 3, 100.0, row.ks_over_k);
  PairCollisionSetup s;
  s.dt_fraction = 1e-3;
  s.angle = 10.0 * pi / 180.0;
  const auto r = simulate_pair_collision(m, s);
  INFO("Ks/K = " << row.ks_over_k);
  // The lever arm a - delta/2 and the finite overlap shift beta by up to ~1 % of (1 + beta).
  CHECK(r.tangential_restitution == Approx(row.beta0).margin(0.015));
  CHECK(r.angular_momentum_error < 1e-12);
  CHECK(r.restitution_measured == Approx(1.0).margin(1e-3));
}

TEST_CASE("soft engine: damping and clamping shift the sticking beta0 as the Material predicts", "[soft][collide]") {
  // The contact point oscillates at omega_t for the (damped, clamped) contact time: beta0 = -cos(omega_t t_c).
  for (double e : {0.5, 0.9})
    for (double ks : {0.1, 0.4})
      for (bool clamp : {false, true}) {
        const Material m = linear(e, 3, 100.0, ks, clamp);
        PairCollisionSetup s;
        s.dt_fraction = 1e-3;
        s.angle = 10.0 * pi / 180.0;
        INFO("e = " << e << ", Ks/K = " << ks << ", clamp " << clamp);
        CHECK(simulate_pair_collision(m, s).tangential_restitution ==
              Approx(m.sticking_tangential_restitution()).margin(0.01));
      }
}

TEST_CASE("soft engine: grazing impacts slide with Walton's Coulomb branch, the crossover where it predicts",
          "[soft][collide]") {
  const double e = 0.9, mu = 0.3, ks = 0.2;
  const Material m = linear(e, 3, mu, ks);
  const CollisionLaw walton = CollisionLaw::rough(e, mu, m.sticking_tangential_restitution());
  // Crossover: cot(gamma_c) = (1 + beta0) / (3.5 mu (1 + e)).
  const double gamma_c = std::atan(3.5 * mu * (1 + e) / (1 + walton.beta0));
  for (double degrees : {60.0, 70.0, 80.0, 85.0}) {
    const double angle = degrees * pi / 180.0;
    REQUIRE(angle > gamma_c);
    PairCollisionSetup s;
    s.dt_fraction = 1e-3;
    s.angle = angle;
    const auto r = simulate_pair_collision(m, s);
    const double predicted = walton.tangential_restitution(std::cos(angle), std::sin(angle), 0.4);
    INFO(degrees << " degrees");
    // Pure sliding: the Coulomb impulse mu (1 + e) g_n fixes beta; a 1 % band covers the lever arm.
    CHECK(r.tangential_restitution == Approx(predicted).margin(0.01 * (1 + std::abs(predicted))));
    CHECK(r.angular_momentum_error < 1e-12);
  }
  // Below the crossover the contact sticks for most of the impact: beta is well above the sliding line.
  PairCollisionSetup s;
  s.dt_fraction = 1e-3;
  s.angle = 0.5 * gamma_c;
  const auto r = simulate_pair_collision(m, s);
  const double sliding_line = -1.0 + mu * (1 + e) * 3.5 / std::tan(s.angle);
  CHECK(r.tangential_restitution < sliding_line);
  CHECK(r.tangential_restitution > 0.5);
}

TEST_CASE("soft engine: collision set-up errors name the option", "[soft][collide][input]") {
  const Material m = linear(0.5);
  PairCollisionSetup s;
  s.angle = 2.0;
  REQUIRE_THROWS_WITH(simulate_pair_collision(m, s), Catch::Contains("--angle = 2") && Catch::Contains("[0, 1.57"));
  s = PairCollisionSetup{};
  s.phase = -0.1;
  REQUIRE_THROWS_WITH(simulate_pair_collision(m, s), Catch::Contains("--phase = -0.1"));
  MaterialInput rigid;
  rigid.restitution = 0.5;
  rigid.stiffness_required = false;
  REQUIRE_THROWS_WITH(simulate_pair_collision(Material(rigid), PairCollisionSetup{}), Catch::Contains("no stiffness"));
}

TEST_CASE("soft engine: disks slide with Walton's Coulomb branch for q = 1/2", "[soft][collide]") {
  const double e = 0.9, mu = 0.3;
  const Material m = linear(e, 2, mu, 0.2);
  const CollisionLaw walton = CollisionLaw::rough(e, mu, m.sticking_tangential_restitution());
  for (double degrees : {70.0, 80.0}) {
    PairCollisionSetup s;
    s.dimension = 2;
    s.dt_fraction = 1e-3;
    s.angle = degrees * pi / 180.0;
    const auto r = simulate_pair_collision(m, s);
    // A disk's q = 1/2 gives the factor 1 + 1/q = 3 in the sliding branch.
    const double predicted = walton.tangential_restitution(std::cos(s.angle), std::sin(s.angle), 0.5);
    INFO(degrees << " degrees");
    CHECK(r.tangential_restitution == Approx(predicted).margin(0.01 * (1 + std::abs(predicted))));
    CHECK(r.angular_momentum_error < 1e-12);
  }
}

namespace {
// A collision with the step check off, to see what the integrator does on either side of the limit.
soft::PairCollisionResult unchecked(const Material& m, double dt_fraction, double angle_degrees = 0.0,
                                    double tangential_damping = 0.0) {
  PairCollisionSetup s;
  s.dt_fraction = dt_fraction;
  s.angle = angle_degrees * pi / 180.0;
  s.tangential_damping = tangential_damping;
  s.dimension = m.dimension();
  s.check_step = false;
  return simulate_pair_collision(m, s);
}

std::string message_of_step(const Material& m, double dt_fraction, double tangential_damping = 0.0) {
  PairCollisionSetup s;
  s.dt_fraction = dt_fraction;
  s.angle = 0.5;
  s.tangential_damping = tangential_damping;
  s.dimension = m.dimension();
  try {
    (void)simulate_pair_collision(m, s);
  } catch (const InputError& error) {
    return error.what();
  }
  return "";
}
} // namespace

TEST_CASE("soft engine: beyond the explicit limit the normal dashpot makes energy, within it it does not",
          "[soft][collide][step]") {
  const Material m = linear(0.001);
  // C dt / m_eff = 2 dt_fraction |ln e| meets 1/2 - (omega dt)^2 / 8 at dt_fraction = 0.03553.
  const double limit = 0.03553;
  CHECK(message_of_step(m, 0.99 * limit).empty());
  CHECK_THAT(message_of_step(m, 1.01 * limit), Catch::Contains("makes the normal dashpot unstable"));
  // Well inside the limit the step gives e = 0.001 within its first-order error (nearer the limit the
  // step-to-step mode decays slowly: 0.0017 at 0.85 times it, 0.02 at 0.93).
  CHECK(unchecked(m, 0.7 * limit).restitution_measured == Approx(0.001).margin(3e-4));
  // Beyond it the spheres leave faster than they came (e was 1.6 at 1.4 times the limit); the check
  // had allowed up to 2.0 times.
  CHECK(unchecked(m, 1.4 * limit).restitution_measured > 1.0);
}

TEST_CASE("soft engine: beyond the explicit limit the tangential dashpot makes energy, within it it does not",
          "[soft][collide][step]") {
  // A contact that never slides (mu = 1e6), so that nothing caps the tangential force; e = 0.7 at
  // dt = t_c / 50 puts the limit at a tangential damping of 10.0.
  const int dimension = GENERATE(2, 3);
  const Material m = linear(0.7, dimension, 1e6);
  const double limit = dimension == 3 ? 10.0 : 11.67;
  INFO("D = " << dimension);
  CHECK(message_of_step(m, 0.02, 0.995 * limit).empty());
  CHECK_THAT(message_of_step(m, 0.02, 1.005 * limit), Catch::Contains("makes the tangential dashpot unstable"));
  const auto within = unchecked(m, 0.02, 30.0, 0.9 * limit);
  CHECK(std::abs(within.tangential_restitution) < 1.0);
  CHECK(within.energy_loss_fraction > 0.3);
  const auto beyond = unchecked(m, 0.02, 30.0, 1.2 * limit);
  CHECK(std::abs(beyond.tangential_restitution) > 10.0);
  CHECK(beyond.energy_loss_fraction < 0.0);
}

TEST_CASE("soft engine: a grazing impact on a soft spring touches at the angle asked for", "[soft][collide]") {
  // K = 100 for spheres of mass pi/6 (k* = 100 at a shear rate of 1): the contact lasts 0.16, and at
  // 89.3 degrees the spheres, both started on the x axis, had slid past each other without touching.
  MaterialInput in;
  in.restitution = 0.7;
  in.friction = 0.5;
  in.stiffness = 100.0;
  in.shear_rate = 0.0;
  const Material m(in);
  for (const double degrees : {89.3, 89.6, 89.9}) {
    PairCollisionSetup s;
    s.angle = degrees * pi / 180.0;
    s.phase = 0.125;
    const auto r = simulate_pair_collision(m, s);
    INFO("angle " << degrees);
    // They touch (the contact then ends by the spheres sliding apart over their curvature, long before
    // a rebound would end it) and lose energy.
    CHECK(r.contact_time_measured > 0.0);
    CHECK(r.energy_loss_fraction >= 0.0);
    CHECK(std::abs(r.tangential_restitution) <= 1.0);
  }
}
