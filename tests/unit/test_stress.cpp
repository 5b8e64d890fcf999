#include <cmath>

#include <catch2/catch.hpp>

#include "common/box.hpp"
#include "common/observables/stress.hpp"
#include "common/observables/temperature.hpp"
#include "tests/support/test_random.hpp"

using namespace bagnold;

TEST_CASE("contact virial of a compressed pair: p = F |r| / (D V), positive in compression", "[stress]") {
  StressAccumulator<3> acc;
  const Vec<3> r(0.9, 0.0, 0.0); // x_i - x_j: i sits to the right of j, overlapping by 0.1
  const Vec<3> f(2.5, 0.0, 0.0); // repulsive force on i points away from j
  acc.add_contact_force(r, f);
  const auto s = acc.finish(10.0, 1.0);
  CHECK(s.contact_pressure() == Approx(2.5 * 0.9 / (3 * 10.0)));
  CHECK(s.contact(0, 0) == Approx(0.225));
  CHECK(s.kinetic.isZero());
  // A second window starts empty.
  CHECK(acc.finish(10.0, 1.0).total().isZero());
}

TEST_CASE("shear stress, normal-stress differences and pressure from a known tensor", "[stress]") {
  StressSample<3> s;
  s.kinetic << 3, -1, 0, -1, 2, 0, 0, 0, 1;
  CHECK(s.pressure() == Approx(2.0));
  CHECK(s.shear_stress() == Approx(1.0));
  CHECK(s.first_normal_difference() == Approx(-1.0));
  CHECK(s.second_normal_difference() == Approx(-1.0));
  StressSample<2> s2;
  s2.contact << 1, -0.3, -0.7, 3; // not symmetric (frictional torques): tau is the symmetric part
  CHECK(s2.pressure() == Approx(2.0));
  CHECK(s2.shear_stress() == Approx(0.5));
  CHECK(s2.second_normal_difference() == 0.0);
}

TEMPLATE_TEST_CASE_SIG("kinetic stress uses peculiar velocities: a sheared gas is isotropic with p = n m T", "[stress]",
                       ((int D), D), 2, 3) {
  test::TestRandom rng(3);
  const double shear_rate = 2.0, T = 0.3, m = 1.7;
  const Vec<D> L = Vec<D>::Constant(10.0);
  Box<D> box(L, shear_rate);
  const int n = 200000;
  StressAccumulator<D> peculiar, lab;
  ParticleSet<D> p;
  for (int i = 0; i < n; ++i) {
    const Vec<D> x = rng.in_box<D>(L);
    Vec<D> c;
    for (int k = 0; k < D; ++k) c[k] = std::sqrt(T) * rng.normal();
    const Vec<D> v = c + box.streaming_velocity(x);
    peculiar.add_kinetic(m, box.peculiar_velocity(x, v));
    lab.add_kinetic(m, v);
    if (i < 20000) p.add(x, v, 0.5, m / ball_volume<D>(0.5));
  }
  const auto s = peculiar.finish(box.volume(), 1.0);
  const double nmT = n * m * T / box.volume();
  // Each diagonal entry is a mean of n chi-square(1) terms: relative standard error sqrt(2/n) = 0.3 %.
  for (int k = 0; k < D; ++k) CHECK(s.kinetic(k, k) == Approx(nmT).epsilon(5 * std::sqrt(2.0 / n)));
  CHECK(std::abs(s.shear_stress()) < 5 * nmT / std::sqrt(n));
  // Lab velocities add rho gammadot^2 <y^2> = n m gammadot^2 L^2/12 / V to P_xx: the bug this guards.
  const auto wrong = lab.finish(box.volume(), 1.0);
  CHECK(wrong.kinetic(0, 0) - nmT == Approx(n * m * shear_rate * shear_rate * 100.0 / 12 / box.volume()).epsilon(0.02));
  // The temperature helper agrees: T per unit mass from peculiar velocities.
  CHECK(translational_temperature(p, box) == Approx(T).epsilon(5 * std::sqrt(2.0 / (D * 20000.0))));
}

TEMPLATE_TEST_CASE_SIG("free-flight kinetic integral matches quadrature through the sheared boundary", "[stress]",
                       ((int D), D), 2, 3) {
  test::TestRandom rng(4);
  const Vec<D> L = Vec<D>::Constant(4.0);
  const Box<D> box(L, 1.3, 0.7);
  for (int trial = 0; trial < 20; ++trial) {
    const Vec<D> x0 = rng.in_box<D>(L);
    const Vec<D> v0 = 3.0 * rng.in_box<D>(L); // fast enough to cross y = +-L/2 in many trials
    const double duration = 1.5, m = 0.8;
    const Mat<D> exact = free_flight_kinetic_integral<D>(m, box.peculiar_velocity(x0, v0), v0.y(), 1.3, duration);
    // Simpson's rule on C(t) of the particle as the box sees it, wrapped at every instant.
    const int steps = 2000;
    Mat<D> quad = Mat<D>::Zero();
    for (int k = 0; k <= steps; ++k) {
      const double t = duration * k / steps;
      Vec<D> x = x0 + t * v0, v = v0;
      box.wrap(x, v);
      const Vec<D> c = box.peculiar_velocity(x, v);
      const double w = (k == 0 || k == steps) ? 1 : (k % 2 ? 4 : 2);
      quad += w * m * c * c.transpose();
    }
    quad *= duration / (3.0 * steps);
    CHECK((quad - exact).norm() < 1e-9 * exact.norm());
  }
}

TEST_CASE("collisional transfer: sum r_ij (x) dp_i / (V T)", "[stress]") {
  StressAccumulator<2> acc;
  acc.add_collision_impulse(Vec<2>(0.6, 0.8), Vec<2>(1.2, 1.6)); // dp along r: repulsive
  acc.add_collision_impulse(Vec<2>(-1.0, 0.0), Vec<2>(-0.5, 0.0));
  const auto s = acc.finish(4.0, 2.0);
  CHECK(s.contact(0, 0) == Approx((0.6 * 1.2 + 0.5) / 8.0));
  CHECK(s.contact(1, 1) == Approx(0.8 * 1.6 / 8.0));
  CHECK(s.contact(0, 1) == Approx(0.6 * 1.6 / 8.0));
  CHECK(s.contact_pressure() > 0);
}

TEST_CASE("rotational temperature counts one rotational degree of freedom per disk, three per sphere", "[stress]") {
  ParticleSet<2> disks;
  disks.add(Vec<2>::Zero(), Vec<2>::Zero(), 0.5, 1.0);
  disks.spin[0] = 2.0;
  CHECK(rotational_temperature(disks) == Approx(disks.inertia[0] * 4.0 / disks.mass[0]));
  CHECK(disks.inertia[0] == Approx(0.5 * disks.mass[0] * 0.25));
  ParticleSet<3> spheres;
  spheres.add(Vec<3>::Zero(), Vec<3>::Zero(), 0.5, 1.0);
  spheres.spin[0] = Eigen::Vector3d(1.0, 2.0, 2.0);
  CHECK(rotational_temperature(spheres) == Approx(spheres.inertia[0] * 9.0 / (3 * spheres.mass[0])));
  CHECK(spheres.inertia[0] == Approx(0.4 * spheres.mass[0] * 0.25));
}
