#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <vector>

#include <catch2/catch.hpp>

#include "common/errors.hpp"
#include "common/packing.hpp"

using namespace bagnold;

namespace {

// Smallest gap ratio r_ij / (a_i + a_j) - 1 over all pairs, by brute force with the box's own
// minimum image (independent of the cell grid and of the quench's neighbour list).
template <int D>
double smallest_gap(const InitialState<D>& state) {
  const auto& p = state.particles;
  double gap = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double r = state.box.separation(p.position[i], p.position[j]).r.norm();
      gap = std::min(gap, r / (p.radius[i] + p.radius[j]) - 1.0);
    }
  return gap;
}

template <int D>
void check_packing(const InitialState<D>& state, const PackingSpec& spec, double shear_rate) {
  const auto& p = state.particles;
  REQUIRE(p.size() == spec.N);
  // The box is a cube (square) at the target solid fraction, to round-off.
  for (int k = 1; k < D; ++k) CHECK(state.box.length(k) == state.box.length(0));
  CHECK(p.solid_volume() / state.box.volume() == Approx(spec.nu).epsilon(1e-12));
  CHECK(state.box.shear_rate() == shear_rate);
  CHECK(state.box.offset() == 0.0);

  const double a_lo = 0.5 * spec.diameter * (1.0 - spec.polydispersity);
  const double a_hi = 0.5 * spec.diameter * (1.0 + spec.polydispersity);
  for (std::size_t i = 0; i < p.size(); ++i) {
    REQUIRE(state.box.contains(p.position[i]));
    REQUIRE(p.velocity[i] == Vec<D>::Zero());
    REQUIRE(angular_norm2(p.spin[i]) == 0.0);
    REQUIRE(p.radius[i] >= a_lo);
    REQUIRE(p.radius[i] <= a_hi);
    REQUIRE(p.mass[i] == Approx(spec.density * ball_volume<D>(p.radius[i])).epsilon(1e-14));
    REQUIRE(p.inertia[i] == Approx(inertia_factor<D> * p.mass[i] * p.radius[i] * p.radius[i]).epsilon(1e-14));
  }
  // Strictly no overlap, with the documented clearance (less a hair of round-off).
  const double gap = smallest_gap(state);
  INFO("smallest gap ratio " << gap);
  CHECK(gap > 0.0);
  CHECK(gap >= packing_clearance * (1.0 - 1e-9));
}

template <int D>
double dense_nu() {
  return D == 2 ? 0.82 : 0.60;
}

// Temperature per unit mass, the project's convention: sum m |c|^2 / (D sum m).
template <int D>
double temperature_of(const ParticleSet<D>& p) {
  double kinetic = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) kinetic += p.mass[i] * p.velocity[i].squaredNorm();
  return kinetic / (D * p.total_mass());
}

template <int D>
Vec<D> momentum_of(const ParticleSet<D>& p) {
  Vec<D> m = Vec<D>::Zero();
  for (std::size_t i = 0; i < p.size(); ++i) m += p.mass[i] * p.velocity[i];
  return m;
}

} // namespace

TEMPLATE_TEST_CASE_SIG("dense packings reach nu exactly with no overlap", "[packing]", ((int D), D), 2, 3) {
  const double shear_rate = 1.0;
  SECTION("monodisperse") {
    const PackingSpec spec{1000, dense_nu<D>()};
    Random rng(1, 10);
    check_packing(make_packing<D>(spec, rng, shear_rate), spec, shear_rate);
  }
  SECTION("polydispersity 0.2") {
    const PackingSpec spec{1000, dense_nu<D>(), 1.0, 0.2};
    Random rng(2, 10);
    check_packing(make_packing<D>(spec, rng, shear_rate), spec, shear_rate);
  }
  SECTION("the largest accepted nu, polydispersity 0.2") {
    const PackingSpec spec{500, packing_max_nu<D>, 1.0, 0.2};
    Random rng(3, 10);
    check_packing(make_packing<D>(spec, rng, shear_rate), spec, shear_rate);
  }
}

TEMPLATE_TEST_CASE_SIG("dilute, polydisperse and rescaled packings", "[packing]", ((int D), D), 2, 3) {
  SECTION("dilute") {
    const PackingSpec spec{800, 0.05};
    Random rng(4);
    check_packing(make_packing<D>(spec, rng, 0.0), spec, 0.0);
  }
  SECTION("moderate nu, the widest polydispersity") {
    const PackingSpec spec{800, 0.4, 1.0, 0.5};
    Random rng(5);
    check_packing(make_packing<D>(spec, rng, -2.0), spec, -2.0);
  }
  SECTION("physical diameter and density: the quench is free of units") {
    const PackingSpec spec{600, 0.5, 2.0e-3, 0.1, 2500.0};
    Random rng(6);
    check_packing(make_packing<D>(spec, rng, 30.0), spec, 30.0);
  }
  SECTION("few particles, just enough for minimum image") {
    const PackingSpec spec{20, 0.5};
    Random rng(7);
    check_packing(make_packing<D>(spec, rng, 1.0), spec, 1.0);
  }
}

TEMPLATE_TEST_CASE_SIG("polydisperse diameters are uniform in d [1 - p, 1 + p]", "[packing][statistics]", ((int D), D),
                       2, 3) {
  const PackingSpec spec{1000, 0.3, 1.5, 0.4};
  Random rng(8);
  const auto state = make_packing<D>(spec, rng, 1.0);
  double sum = 0.0, lo = INFINITY, hi = 0.0;
  for (double a : state.particles.radius) {
    sum += 2.0 * a;
    lo = std::min(lo, 2.0 * a);
    hi = std::max(hi, 2.0 * a);
  }
  const double mean = sum / spec.N;
  const double width = 2.0 * spec.polydispersity * spec.diameter;
  // Uniform on an interval of this width: standard deviation width / sqrt(12).
  CHECK(std::abs(mean - spec.diameter) < 5.0 * width / std::sqrt(12.0 * spec.N));
  // Both ends are approached: the extreme of 1000 uniform draws lies within width/100 of the end
  // with probability 1 - (0.99)^1000 > 0.9999.
  CHECK(lo < spec.diameter * (1 - spec.polydispersity) + width / 100);
  CHECK(hi > spec.diameter * (1 + spec.polydispersity) - width / 100);
}

TEMPLATE_TEST_CASE_SIG("the same seed gives bit-identical packings, another seed or stream does not", "[packing]",
                       ((int D), D), 2, 3) {
  const PackingSpec spec{500, dense_nu<D>(), 1.0, 0.2};
  Random a(123, 4), b(123, 4), other_seed(124, 4), other_stream(123, 5);
  const auto first = make_packing<D>(spec, a, 1.0);
  const auto again = make_packing<D>(spec, b, 1.0);
  REQUIRE(first.box.lengths() == again.box.lengths());
  REQUIRE(first.particles.radius == again.particles.radius);
  REQUIRE(first.particles.position == again.particles.position);
  CHECK(a.state() == b.state()); // both generators were advanced identically

  for (Random* rng : {&other_seed, &other_stream}) {
    const auto other = make_packing<D>(spec, *rng, 1.0);
    std::size_t same = 0;
    for (std::size_t i = 0; i < spec.N; ++i) same += other.particles.position[i] == first.particles.position[i];
    CHECK(same == 0);
  }
}

TEMPLATE_TEST_CASE_SIG("draw_packing_box gives the box and extreme radii of the packing, without it", "[packing]",
                       ((int D), D), 2, 3) {
  const double polydispersity = GENERATE(0.0, 0.3);
  const PackingSpec spec{300, dense_nu<D>(), 1.5, polydispersity};
  Random rng(77, 0);
  const PackingDraw draw = draw_packing_box<D>(spec, rng); // a copy: rng is not advanced
  const auto packed = make_packing<D>(spec, rng, 0.0);
  for (int k = 0; k < D; ++k) CHECK(packed.box.length(k) == draw.side);
  const auto [lo, hi] = std::minmax_element(packed.particles.radius.begin(), packed.particles.radius.end());
  CHECK(*lo == draw.smallest_radius);
  CHECK(*hi == draw.largest_radius);
  REQUIRE_THROWS_WITH(draw_packing_box<D>({300, 0.99}, Random(1)), Catch::Contains("state.nu"));
}

TEMPLATE_TEST_CASE_SIG("invalid packing specs are rejected with the field, value and range", "[packing]", ((int D), D),
                       2, 3) {
  Random rng(9);
  auto rejects = [&](const PackingSpec& spec, const std::string& text) {
    INFO("expecting: " << text);
    CHECK_THROWS_AS(make_packing<D>(spec, rng, 1.0), InputError);
    CHECK_THROWS_WITH(make_packing<D>(spec, rng, 1.0), Catch::Contains(text));
  };
  const std::string max_nu = fmt::format("{}", packing_max_nu<D>);
  const std::string too_dense = fmt::format("{}", packing_max_nu<D> + 0.01);
  rejects({1, 0.3}, "state.N = 1 is outside the allowed range [2, ");
  rejects({0, 0.3}, "state.N = 0");
  rejects({100, 0.0}, "state.nu = 0 is outside the allowed range (0, " + max_nu + "]");
  rejects({100, -0.2}, "state.nu = -0.2");
  rejects({100, packing_max_nu<D> + 0.01},
          "state.nu = " + too_dense + " is outside the allowed range (0, " + max_nu + "]");
  rejects({100, NAN}, "state.nu = nan");
  rejects({100, 0.3, 0.0}, "material.d = 0 is outside the allowed range (0, inf)");
  rejects({100, 0.3, 1.0, -0.1}, "state.polydispersity = -0.1 is outside the allowed range [0, 0.5]");
  rejects({100, 0.3, 1.0, 0.6}, "state.polydispersity = 0.6 is outside the allowed range [0, 0.5]");
  rejects({100, 0.3, 1.0, 0.0, -1.0}, "material.rho_p = -1 is outside the allowed range (0, inf)");
  // Too few particles for minimum image at this nu: the box would be under ~2 diameters wide.
  rejects({3, 0.55}, "state.N = '3' is invalid: expected a box side of at least");
  CHECK_THROWS_WITH(make_packing<D>({100, 0.3}, rng, NAN), Catch::Contains("flow.shear_rate"));
}

TEST_CASE("a quench that keeps jamming ends in a runtime_error, quickly", "[packing]") {
  // 20 polydisperse disks at the largest accepted nu: the jamming density of so small a system
  // fluctuates widely and about half of such samples jam in all attempts. Each seed must either give
  // a valid packing or say why not; at least one of these seeds exercises the failure.
  const PackingSpec spec{20, packing_max_nu<2>, 1.0, 0.2};
  int failures = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    Random rng(seed);
    try {
      const auto state = make_packing<2>(spec, rng, 1.0);
      check_packing(state, spec, 1.0);
    } catch (const InputError&) {
      FAIL("an accepted spec must not be rejected as input");
    } catch (const std::runtime_error& e) {
      ++failures;
      const std::string expected = fmt::format("make_packing: no packing of 20 particles at nu = {} in {} attempts",
                                               packing_max_nu<2>, packing_max_attempts);
      CHECK_THAT(e.what(), Catch::Contains(expected) && Catch::Contains("lower state.nu"));
    }
  }
  CHECK(failures > 0);
}

TEMPLATE_TEST_CASE_SIG("Maxwellian velocities: zero momentum, exact temperature, equipartition, normal shape",
                       "[packing][statistics]", ((int D), D), 2, 3) {
  // Widest polydispersity: masses differ by (1.5 / 0.5)^D, so equipartition is really tested.
  const PackingSpec spec{1000, 0.3, 1.0, 0.5, 3.0};
  Random rng(10);
  auto state = make_packing<D>(spec, rng, 1.0);
  auto& p = state.particles;
  const auto positions = p.position;
  const double T = 2.5;
  set_maxwellian_velocities(p, rng, T);

  CHECK(temperature_of(p) == Approx(T).epsilon(1e-12));
  // Zero to round-off: compare with the momentum scale sum_i m_i sqrt(T).
  CHECK(momentum_of(p).norm() < 1e-12 * p.total_mass() * std::sqrt(T));
  CHECK(p.position == positions);

  // Equipartition at T per unit mass: m_i <c_ik^2> = T <m>, so w = c_ik sqrt(m_i / (T <m>)) is standard
  // normal for every particle: n = N D samples.
  const double mean_mass = p.total_mass() / static_cast<double>(spec.N);
  const double n = static_cast<double>(spec.N * D);
  double m1 = 0.0, m2 = 0.0, m4 = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int k = 0; k < D; ++k) {
      const double w = p.velocity[i][k] * std::sqrt(p.mass[i] / (T * mean_mass));
      m1 += w;
      m2 += w * w;
      m4 += w * w * w * w;
    }
  m1 /= n;
  m2 /= n;
  m4 /= n;
  CHECK(std::abs(m1) < 5.0 / std::sqrt(n));
  CHECK(std::abs(m2 - 1.0) < 5.0 * std::sqrt(2.0 / n));
  CHECK(std::abs(m4 / (m2 * m2) - 3.0) < 5.0 * std::sqrt(24.0 / n));

  // Equipartition: the light and the heavy half have the same m |c|^2 / D. Per component m c^2 / (T <m>) is
  // chi-square with one degree of freedom (mean 1, variance 2).
  std::vector<double> sorted_mass = p.mass;
  std::nth_element(sorted_mass.begin(), sorted_mass.begin() + spec.N / 2, sorted_mass.end());
  const double median = sorted_mass[spec.N / 2];
  double light = 0.0, heavy = 0.0;
  double n_light = 0.0, n_heavy = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double e = p.mass[i] * p.velocity[i].squaredNorm() / (T * mean_mass);
    if (p.mass[i] < median) {
      light += e;
      n_light += D;
    } else {
      heavy += e;
      n_heavy += D;
    }
  }
  CHECK(std::abs(light / n_light - 1.0) < 5.0 * std::sqrt(2.0 / n_light));
  CHECK(std::abs(heavy / n_heavy - 1.0) < 5.0 * std::sqrt(2.0 / n_heavy));
}

TEMPLATE_TEST_CASE_SIG("Maxwellian velocities: reproducible, zero temperature, invalid input", "[packing]",
                       ((int D), D), 2, 3) {
  const PackingSpec spec{100, 0.2};
  Random packing_rng(11);
  const auto state = make_packing<D>(spec, packing_rng, 1.0);
  auto a = state.particles, b = state.particles;
  Random ra(12), rb(12);
  set_maxwellian_velocities(a, ra, 1.0);
  set_maxwellian_velocities(b, rb, 1.0);
  CHECK(a.velocity == b.velocity);

  set_maxwellian_velocities(a, ra, 0.0);
  for (const auto& v : a.velocity) REQUIRE(v == Vec<D>::Zero());

  CHECK_THROWS_WITH(set_maxwellian_velocities(a, ra, -1.0),
                    Catch::Contains("state.temperature = -1 is outside the allowed range [0, inf)"));
  CHECK_THROWS_AS(set_maxwellian_velocities(a, ra, NAN), InputError);

  // One particle at rest is the only zero-momentum state: a positive temperature cannot be met.
  ParticleSet<D> one;
  one.add(Vec<D>::Zero(), Vec<D>::Zero(), 0.5, 1.0);
  CHECK_THROWS_WITH(set_maxwellian_velocities(one, ra, 1.0), Catch::Contains("state.temperature"));
  set_maxwellian_velocities(one, ra, 0.0);
  CHECK(one.velocity[0] == Vec<D>::Zero());

  ParticleSet<D> none;
  CHECK_NOTHROW(set_maxwellian_velocities(none, ra, 1.0));
}

TEMPLATE_TEST_CASE_SIG("the shear profile adds shear_rate * y along x", "[packing]", ((int D), D), 2, 3) {
  const double shear_rate = 1.7;
  const PackingSpec spec{300, 0.4};
  Random rng(13);
  auto state = make_packing<D>(spec, rng, shear_rate);
  auto& p = state.particles;
  set_maxwellian_velocities(p, rng, 0.8);
  const auto peculiar = p.velocity;
  add_shear_profile(p, state.box);
  for (std::size_t i = 0; i < p.size(); ++i) {
    Vec<D> expected = peculiar[i];
    expected.x() += shear_rate * p.position[i].y();
    REQUIRE((p.velocity[i] - expected).norm() < 1e-14);
    // The box's peculiar velocity undoes it.
    REQUIRE((state.box.peculiar_velocity(p.position[i], p.velocity[i]) - peculiar[i]).norm() < 1e-14);
  }
}
