#include <algorithm>
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include "common/errors.hpp"
#include "common/head_on_collision.hpp"

using namespace bagnold;

namespace {
HeadOnCollisionSetup setup_for(double e, double dt_fraction, double phase, int dimension = 3) {
  HeadOnCollisionSetup s;
  s.law = SpringDashpot::from_stiffness_and_restitution(1e5, e, PairMass::equal(s.mass));
  s.dt_fraction = dt_fraction;
  s.phase = phase;
  s.dimension = dimension;
  return s;
}

// Phase-averaged errors over `phases` contact phases spread evenly within a step.
struct Errors {
  double restitution, contact_time;
};
Errors errors(double e, double dt_fraction, double phase) {
  const auto r = simulate_head_on_collision(setup_for(e, dt_fraction, phase));
  return {r.restitution_error(), r.contact_time_error()};
}
} // namespace

TEST_CASE("a head-on collision at dt = t_c/1000 reproduces Npb1 and Npb2 to 1e-3 for any contact phase",
          "[collide]") {
  const double e = GENERATE(0.1, 0.3, 0.5, 0.7, 0.9, 0.99);
  const double phase = GENERATE(0.0, 0.25, 0.5, 0.75, 0.999);
  const int dimension = GENERATE(2, 3);
  const auto r = simulate_head_on_collision(setup_for(e, 1e-3, phase, dimension));
  INFO("e = " << e << ", phase = " << phase << ", D = " << dimension);
  CHECK(std::abs(r.restitution_error()) < 1e-3);
  CHECK(std::abs(r.contact_time_error()) < 1e-3);
  CHECK(r.restitution_predicted == Approx(e).epsilon(1e-12));
}

// Worst and mean restitution error over contact phases spread evenly within a step. The worst case
// sits in a window of phases whose width shrinks with dt, so the sampling is refined with dt.
struct PhaseSweep {
  double worst, mean;
};
PhaseSweep sweep_phases(double e, double dt_fraction, int phases) {
  PhaseSweep s{0.0, 0.0};
  for (int k = 0; k < phases; ++k) {
    const double err = errors(e, dt_fraction, (k + 0.5) / phases).restitution;
    s.worst = std::max(s.worst, std::abs(err));
    s.mean += err / phases;
  }
  return s;
}

TEST_CASE("one collision converges at first order in dt; the phase average at second order", "[collide]") {
  // The force switches on and off inside a step; sampling it at the step ends costs one collision an
  // O(dt) error for some contact phases. Averaged over phases this cancels and leaves O(dt^2).
  for (double e : {0.3, 0.7, 0.9}) {
    const std::vector<double> fractions{1.0 / 50, 1.0 / 100, 1.0 / 200, 1.0 / 400};
    std::vector<PhaseSweep> sweeps;
    for (double f : fractions) sweeps.push_back(sweep_phases(e, f, static_cast<int>(8 / f)));
    for (std::size_t k = 0; k + 1 < fractions.size(); ++k) {
      const double order_worst = std::log2(sweeps[k].worst / sweeps[k + 1].worst);
      const double order_mean = std::log2(std::abs(sweeps[k].mean / sweeps[k + 1].mean));
      INFO("e = " << e << ", dt = t_c * " << fractions[k] << ": orders " << order_worst << ", " << order_mean);
      CHECK(order_worst == Approx(1.0).margin(0.2));
      CHECK(order_mean == Approx(2.0).margin(0.3));
    }
  }
}

TEST_CASE("at the default dt = t_c/50 one collision is off by up to ~1.5e-2 in e, the phase average by ~1e-3",
          "[collide]") {
  // Documented in docs/collide.md: worst |e error| 8.7e-3 (e = 0.1), 1.5e-2 (0.3), 1.4e-2 (0.5),
  // 9.5e-3 (0.7), 3.6e-3 (0.9); phase-averaged at most 1.0e-3.
  for (double e : {0.1, 0.3, 0.5, 0.7, 0.9, 0.99}) {
    const auto s = sweep_phases(e, 0.02, 400);
    INFO("e = " << e << ": worst error " << s.worst << ", phase-averaged " << s.mean);
    CHECK(s.worst < 0.02);
    CHECK(std::abs(s.mean) < 1.5e-3);
    CHECK(std::abs(s.mean) < 0.2 * s.worst);
  }
}

TEST_CASE("the clamped (no attraction) law reproduces the realised-restitution table", "[collide]") {
  // VALIDATION 8.1: nominal e -> realised e when the contact ends at zero force.
  const std::vector<std::pair<double, double>> table{
      {0.5, 0.5503}, {0.7, 0.7182}, {0.8, 0.8081}, {0.9, 0.9020}, {0.95, 0.9505}, {0.99, 0.9900}};
  for (auto [nominal, realised] : table) {
    auto s = setup_for(nominal, 1e-3, 0.37);
    s.clamp_attraction = true;
    const auto r = simulate_head_on_collision(s);
    INFO("nominal e = " << nominal);
    CHECK(r.restitution_predicted == Approx(realised).margin(1e-4));
    CHECK(r.restitution_measured == Approx(realised).margin(1e-3));
    CHECK(std::abs(r.contact_time_error()) < 1e-3);
  }
}

TEST_CASE("collision set-up errors name the option and the allowed range", "[collide][input]") {
  auto s = setup_for(0.5, 0.02, 0.0);
  s.phase = 1.0;
  REQUIRE_THROWS_WITH(simulate_head_on_collision(s), Catch::Contains("--phase = 1") && Catch::Contains("[0, 1)"));
  s = setup_for(0.5, 0.02, 0.0);
  s.dt_fraction = 0.0;
  REQUIRE_THROWS_WITH(simulate_head_on_collision(s), Catch::Contains("--dt-fraction = 0"));
  s = setup_for(0.5, 0.02, 0.0);
  s.law.C = 1e6; // far above critical damping
  REQUIRE_THROWS_WITH(simulate_head_on_collision(s), Catch::Contains("material.C") && Catch::Contains("2 m_p K <= C^2"));
  s = setup_for(0.5, 0.02, 0.0);
  s.approach_speed = -1.0;
  REQUIRE_THROWS_WITH(simulate_head_on_collision(s), Catch::Contains("--vn = -1"));
}
