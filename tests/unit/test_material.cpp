#include <cmath>

#include <catch2/catch.hpp>

#include "common/errors.hpp"
#include "common/material.hpp"

using namespace bagnold;

namespace {
MaterialInput linear_input(double e, double kstar) {
  MaterialInput in;
  in.restitution = e;
  in.kstar = kstar;
  return in;
}
} // namespace

TEST_CASE("particle mass and inertia follow the shape in 2D and 3D", "[material]") {
  CHECK(particle_mass(3, 1.0, 1.0) == Approx(pi / 6));
  CHECK(particle_mass(2, 1.0, 1.0) == Approx(pi / 4));
  CHECK(particle_mass(3, 2.0, 3.0) == Approx(3.0 * pi * 8 / 6));
  auto in = linear_input(0.7, 1e4);
  CHECK(Material(in).inertia_factor() == Approx(0.4));
  in.dimension = 2;
  CHECK(Material(in).inertia_factor() == Approx(0.5));
}

TEST_CASE("k* gives K = k* rho_p d^D gammadot^2 and t_c gammadot = 1.6075 / sqrt(k*) when undamped", "[material]") {
  const double kstar = GENERATE(1e2, 1e4, 1e6);
  MaterialInput in = linear_input(1.0, kstar);
  in.diameter = 2.0;
  in.density = 3.0;
  in.shear_rate = 0.5;
  const Material m(in);
  CHECK(m.stiffness() == Approx(kstar * 3.0 * 8.0 * 0.25));
  CHECK(*m.kstar() == Approx(kstar));
  // VALIDATION 0: t_c gammadot = pi sqrt(pi/12) k*^(-1/2) for undamped equal spheres.
  CHECK(m.contact_time() * in.shear_rate == Approx(pi * std::sqrt(pi / 12) / std::sqrt(kstar)).epsilon(1e-12));
  CHECK(pi * std::sqrt(pi / 12) == Approx(1.6075).epsilon(1e-4));
  CHECK(m.bagnold_stress_scale() == Approx(3.0 * 4.0 * 0.25));
  CHECK(m.elastic_stress_scale() == Approx(m.stiffness() / 2.0));
}

TEST_CASE("damping lengthens the contact by 0.6 % at e = 0.7 (VALIDATION 0)", "[material]") {
  const Material damped(linear_input(0.7, 1e4));
  const Material undamped(linear_input(1.0, 1e4));
  CHECK(damped.contact_time() / undamped.contact_time() == Approx(1.006).margin(5e-4));
  CHECK(damped.realised_restitution() == Approx(0.7).epsilon(1e-12));
  CHECK(damped.normal_law().restitution(damped.reference_pair()) == Approx(0.7).epsilon(1e-12));
}

TEST_CASE("K given directly, and without shear", "[material]") {
  MaterialInput in;
  in.restitution = 0.9;
  in.stiffness = 2e5;
  in.shear_rate = 0.0;
  const Material m(in);
  CHECK(m.stiffness() == 2e5);
  CHECK_FALSE(m.kstar().has_value());
}

TEST_CASE("the matched hard law: realised e, mu, and beta0 from the tangential spring", "[material]") {
  MaterialInput in = linear_input(0.5, 1e5);
  in.friction = 0.5;
  in.ks_over_k = 0.1;
  in.clamp_attraction = true;
  const Material m(in);
  const CollisionLaw hard = m.hard_law();
  CHECK(hard.e == Approx(0.5503).margin(1e-4)); // clamped realisation, VALIDATION 8.1
  CHECK(hard.mu == 0.5);
  // beta0 = -cos(omega_t t_c): omega_t / omega_0 = sqrt(3.5 Ks/K), the damped contact lasts
  // sqrt(1 + ln^2 e / pi^2) undamped half-periods, the clamped one 0.8618 of that (VALIDATION 8.1).
  const double phase = pi * std::sqrt(3.5 * 0.1) * std::sqrt(1 + std::log(0.5) * std::log(0.5) / (pi * pi)) * 0.86175;
  CHECK(hard.beta0 == Approx(-std::cos(phase)).margin(1e-3));
  CHECK(m.contact_time() / m.normal_law().contact_time(m.reference_pair()) == Approx(0.862).margin(6e-4));
  CHECK(m.tangential_law().Ks == Approx(0.1 * m.stiffness()));
  CHECK(m.tangential_law().mu == 0.5);

  const Material smooth(linear_input(0.8, 1e5));
  CHECK(smooth.hard_law().beta0 == -1.0);
  CHECK(smooth.hard_law().e == Approx(0.8));
}

TEST_CASE("a Hertz material gets its stiffness from E and nu and a contact time at gammadot d", "[material]") {
  MaterialInput in;
  in.restitution = 0.8;
  in.law = ContactLawKind::hertz;
  in.youngs_modulus = 1e7;
  in.poisson_ratio = 0.3;
  const Material m(in);
  REQUIRE(m.hertz_law().has_value());
  CHECK(m.hertz_law()->restitution() == Approx(0.8).margin(1e-6));
  CHECK(m.hertz_law()->effective_modulus == Approx(1e7 / (2 * (1 - 0.09))));
  // The equivalent linear stiffness is the secant k_H sqrt(delta_max) of an impact at gammadot d = 1:
  // k_H = (4/3) E* sqrt(R*), delta_max from m_eff v^2 / 2 = (2/5) k_H delta_max^(5/2).
  const double E_star = 1e7 / (2 * (1 - 0.09)), R = 0.25, m_eff = pi / 12;
  const double k_H = 4.0 / 3.0 * E_star * std::sqrt(R);
  const double delta_max = std::pow(5.0 * m_eff / (4.0 * k_H), 0.4);
  CHECK(m.stiffness() == Approx(k_H * std::sqrt(delta_max)).epsilon(1e-12));
  CHECK(*m.kstar() == Approx(m.stiffness()).epsilon(1e-12)); // rho_p = d = gammadot = 1
  CHECK(m.contact_time() == Approx(2.9432 * delta_max).epsilon(1e-12));
}

TEST_CASE("beta0 of an undamped linear contact is the VALIDATION 7.2 table", "[material]") {
  auto in = linear_input(1.0, 1e4);
  in.ks_over_k = 0.4;
  CHECK(Material(in).sticking_tangential_restitution() == Approx(0.839).margin(1.5e-3));
  in.ks_over_k = 2.0 / 7.0;
  CHECK(Material(in).sticking_tangential_restitution() == Approx(1.0).margin(1e-12));
}

TEST_CASE("a rigid material (hard run with its own TC time) yields the hard law only", "[material]") {
  MaterialInput in;
  in.restitution = 0.7;
  in.friction = 0.4;
  in.ks_over_k = 0.2;
  in.clamp_attraction = true;
  in.stiffness_required = false;
  const Material m(in);
  CHECK_FALSE(m.has_stiffness());
  CHECK(m.hard_law().e == Approx(0.7182).margin(1e-4)); // the clamped realisation depends on e only
  CHECK(m.hard_law().beta0 == Approx(0.871).margin(1.5e-3));
  CHECK_FALSE(m.kstar().has_value());
  REQUIRE_THROWS_WITH(m.contact_time(), Catch::Contains("has no stiffness") && Catch::Contains("flow.kstar"));
  REQUIRE_THROWS_WITH(m.normal_law(), Catch::Contains("soft contact law"));
}

TEST_CASE("a clamped Hertz contact realises a larger restitution than its damping's nominal e", "[material]") {
  MaterialInput in;
  in.restitution = 0.7;
  in.law = ContactLawKind::hertz;
  in.youngs_modulus = 1e7;
  in.poisson_ratio = 0.3;
  in.clamp_attraction = true;
  const Material m(in);
  CHECK(m.realised_restitution() > 0.7);
  CHECK(m.realised_restitution() < 0.8);
  CHECK(m.hard_law().e == m.realised_restitution());
}

TEST_CASE("material errors name the field, the value and the allowed range", "[material][input]") {
  auto in = linear_input(0.7, 1e4);
  SECTION("e") {
    in.restitution = 1.01;
    REQUIRE_THROWS_WITH(Material(in), Catch::Contains("material.e = 1.01") && Catch::Contains("(0, 1]"));
  }
  SECTION("mu") {
    in.friction = -0.5;
    REQUIRE_THROWS_WITH(Material(in), Catch::Contains("material.mu = -0.5") && Catch::Contains("[0, inf)"));
  }
  SECTION("kstar") {
    in.kstar = 0.0;
    REQUIRE_THROWS_WITH(Material(in), Catch::Contains("flow.kstar = 0") && Catch::Contains("(0, inf)"));
  }
  SECTION("both kstar and K") {
    in.stiffness = 10.0;
    REQUIRE_THROWS_WITH(Material(in), Catch::Contains("flow.kstar and flow.K are both given"));
  }
  SECTION("neither") {
    in.kstar.reset();
    REQUIRE_THROWS_WITH(Material(in), Catch::Contains("give flow.kstar or flow.K"));
  }
  SECTION("kstar without shear") {
    in.shear_rate = 0.0;
    REQUIRE_THROWS_WITH(Material(in), Catch::Contains("flow.kstar needs flow.shear_rate > 0"));
  }
  SECTION("dimension") {
    in.dimension = 4;
    REQUIRE_THROWS_WITH(Material(in), Catch::Contains("state.D = 4") && Catch::Contains("2 or 3"));
  }
  SECTION("diameter") {
    in.diameter = -1.0;
    REQUIRE_THROWS_WITH(Material(in), Catch::Contains("material.d = -1"));
  }
  SECTION("hertz without modulus") {
    in.kstar.reset();
    in.law = ContactLawKind::hertz;
    REQUIRE_THROWS_WITH(Material(in), Catch::Contains("needs material.youngs_modulus"));
  }
  SECTION("hertz for disks") {
    in.kstar.reset();
    in.law = ContactLawKind::hertz;
    in.youngs_modulus = 1e7;
    in.poisson_ratio = 0.3;
    in.dimension = 2;
    REQUIRE_THROWS_WITH(Material(in), Catch::Contains("law of spheres"));
  }
  SECTION("modulus with the linear law") {
    in.youngs_modulus = 1e9;
    REQUIRE_THROWS_WITH(Material(in), Catch::Contains("apply only to material.law = hertz"));
  }
}
