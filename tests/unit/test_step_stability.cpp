// The explicit step's stability limit (common/step_stability.hpp) against the spectral radius of the
// step's own amplification matrix, and the reference pair's modes against their definitions.
#include <cmath>

#include <Eigen/Eigenvalues>
#include <catch2/catch.hpp>
#include <fmt/format.h>

#include "common/errors.hpp"
#include "common/step_stability.hpp"

using namespace bagnold;
using Catch::Matchers::Contains;

namespace {
// One step of x'' = -w^2 x - g x' (dt = 1) as the soft engine takes it, on the state
// (x_n, v_(n-1/2), a_(n-1), a_(n-2)): a_n = -w^2 x_n - g (v_(n-1/2) + (2 a_(n-1) - a_(n-2)) / 2),
// v_(n+1/2) = v_(n-1/2) + a_n, x_(n+1) = x_n + v_(n+1/2). Its largest eigenvalue modulus.
double spectral_radius(double w, double g) {
  const Eigen::RowVector4d a(-w * w, -g, -g, 0.5 * g);
  const Eigen::RowVector4d v = Eigen::RowVector4d(0, 1, 0, 0) + a;
  const Eigen::RowVector4d x = Eigen::RowVector4d(1, 0, 0, 0) + v;
  Eigen::Matrix4d step;
  step << x, v, a, Eigen::RowVector4d(0, 0, 1, 0);
  return Eigen::EigenSolver<Eigen::Matrix4d>(step, false).eigenvalues().cwiseAbs().maxCoeff();
}

Material linear(double e, double mu, double ks_over_k = 2.0 / 7.0, int dimension = 3) {
  MaterialInput in;
  in.dimension = dimension;
  in.restitution = e;
  in.friction = mu;
  in.ks_over_k = ks_over_k;
  in.stiffness = 1e5;
  in.shear_rate = 0.0;
  return Material(in);
}

const StepInputNames names{"engine.dt_fraction", "material.e", "material.tangential_damping", "material.ks_over_k"};

std::string message_of(const Material& m, double dt_fraction, double tangential_damping) {
  try {
    require_stable_step(m, dt_fraction, tangential_damping, names);
  } catch (const InputError& error) {
    return error.what();
  }
  return "";
}
} // namespace

TEST_CASE("explicit_dashpot_limit is where the step's amplification leaves the unit circle", "[step]") {
  const double w = GENERATE(0.0, 0.05, 0.3, 1.0, 1.5, 1.9);
  const double limit = explicit_dashpot_limit(w);
  INFO("omega dt = " << w << ", limit " << limit);
  CHECK(limit == Approx(0.5 - w * w / 8.0));
  for (double below : {0.1, 0.5, 0.9, 0.99}) CHECK(spectral_radius(w, below * limit) <= 1.0 + 1e-9);
  // Beyond it the step grows a mode (at z = -1: the sign flip every step).
  CHECK(spectral_radius(w, 1.01 * limit) > 1.0 + 1e-4);
  CHECK(spectral_radius(w, 1.5 * limit) > 1.1);
}

TEST_CASE("the spring alone is stable up to omega dt = 2, as velocity Verlet", "[step]") {
  CHECK(explicit_dashpot_limit(2.0) == 0.0);
  CHECK(spectral_radius(1.99, 0.0) <= 1.0 + 1e-9);
  CHECK(spectral_radius(2.01, 0.0) > 1.0 + 1e-3);
}

TEST_CASE("ModeStep::largest_step_factor lands on the limit", "[step]") {
  for (const ModeStep mode : {ModeStep{0.0, 0.7}, ModeStep{0.3, 0.9}, ModeStep{1.2, 0.01}, ModeStep{2.5, 0.0}}) {
    const double s = mode.largest_step_factor();
    const ModeStep scaled{s * mode.omega_dt, s * mode.gamma_dt};
    CHECK(scaled.gamma_dt == Approx(scaled.limit()).margin(1e-12));
  }
}

TEST_CASE("the reference pair's modes follow from K, C, Ks and the inertia factor", "[step]") {
  const int dimension = GENERATE(2, 3);
  const Material m = linear(0.7, 0.5, 0.2, dimension);
  const double reduced = m.reference_pair().reduced, dt = 1e-4;
  const ModeStep normal = normal_mode_step(m, dt);
  CHECK(normal.omega_dt == Approx(std::sqrt(1e5 / reduced) * dt));
  CHECK(normal.gamma_dt == Approx(m.normal_law().C / reduced * dt));
  // Spheres I = (2/5) m a^2, disks (1/2) m a^2: the contact point is 3.5 or 3 times lighter.
  const double contact_point = dimension == 3 ? 3.5 : 3.0;
  const ModeStep tangential = tangential_mode_step(m, dt, 2.0);
  CHECK(tangential.omega_dt == Approx(std::sqrt(contact_point * 0.2 * 1e5 / reduced) * dt));
  CHECK(tangential.gamma_dt == Approx(contact_point * 2.0 * m.normal_law().C / reduced * dt));
}

TEST_CASE("require_stable_step refuses the modes beyond the limit and says what is stable", "[step]") {
  // e = 0.001: C dt / m_eff = 2 dt_fraction |ln e| reaches the limit near dt_fraction = 0.0355.
  const Material sticky = linear(0.001, 0.0);
  CHECK(message_of(sticky, 0.035, 0.0).empty());
  const std::string normal = message_of(sticky, 0.04, 0.0);
  CHECK_THAT(normal, Contains("engine.dt_fraction = 0.04 makes the normal dashpot unstable at material.e = 0.001"));
  CHECK_THAT(normal, Contains("use engine.dt_fraction below 0.0355"));
  // Without friction the tangential force is zero whatever its dashpot.
  const Material smooth = linear(0.7, 0.0);
  CHECK(message_of(smooth, 0.02, 1e3).empty());
  // e = 0.7, dt = t_c / 50: (1 + 1/q) Cs dt / m_eff = 3.5 x 0.05 x damping, at the limit near 10.
  const Material rough = linear(0.7, 0.5);
  CHECK(message_of(rough, 0.02, 9.9).empty());
  const std::string tangential = message_of(rough, 0.02, 10.1);
  CHECK_THAT(
      tangential,
      Contains("material.tangential_damping = 10.1 makes the tangential dashpot unstable at engine.dt_fraction"));
  CHECK_THAT(tangential, Contains("use material.tangential_damping below 10 or engine.dt_fraction below 0.0198"));
  const std::string spring = message_of(linear(0.7, 0.5, 300.0), 0.02, 0.0);
  CHECK_THAT(spring, Contains("material.ks_over_k = 300 makes the tangential spring unstable"));
  CHECK_THAT(spring, Contains("use material.ks_over_k below 285.8"));
  // With a tangential dashpot the softer spring it advises must leave room for the dashpot too.
  const std::string damped = message_of(linear(0.7, 0.5, 400.0), 0.02, 1.0);
  CHECK_THAT(damped, Contains("use material.ks_over_k below 257.3"));
  CHECK(message_of(linear(0.7, 0.5, 257.0), 0.02, 1.0).empty());
  CHECK_THAT(message_of(linear(0.7, 0.5, 258.0), 0.02, 1.0), Contains("unstable"));
  // A step far below what a case takes (dt_fraction >= 1e-6) is not advised.
  const std::string strong = message_of(rough, 0.02, 1e6);
  CHECK_THAT(strong, Contains("use material.tangential_damping below 10") && !Contains("engine.dt_fraction below"));
}

namespace {
Material hertz(double e, double mu, double shear_rate) {
  MaterialInput in;
  in.dimension = 3;
  in.restitution = e;
  in.friction = mu;
  in.law = ContactLawKind::hertz;
  in.youngs_modulus = 1e7;
  in.poisson_ratio = 0.3;
  in.shear_rate = shear_rate;
  return Material(in);
}
} // namespace

TEST_CASE("Hertz modes are taken at the reference impact's deepest overlap", "[step]") {
  // At the deepest overlap of an undamped impact at speed v the elastic energy (2/5) k_H delta^(5/2)
  // is m_eff v^2 / 2, so omega^2 = (3/2) k_H sqrt(delta) / m_eff = (15/8) v^2 / delta^2, and with
  // t_c = 2.9432 delta / v (VALIDATION 7.3): omega t_c = sqrt(15/8) 2.9432 = 4.030 at every speed and
  // modulus; the dashpot alpha sqrt(m_eff k_H) delta^(1/4) gives gamma / omega = alpha / sqrt(3/2).
  const double shear_rate = GENERATE(0.0, 1.0, 30.0);
  const Material m = hertz(0.3, 0.5, shear_rate);
  const double dt_fraction = 0.01;
  const ModeStep normal = normal_mode_step(m, dt_fraction * m.contact_time());
  CHECK(normal.omega_dt == Approx(std::sqrt(15.0 / 8.0) * 2.9432 * dt_fraction).epsilon(2e-4));
  CHECK(normal.gamma_dt / normal.omega_dt == Approx(m.hertz_law()->damping / std::sqrt(1.5)));
  // Mindlin's tangential spring ks_over_k dF/d(delta) on the contact point (3.5 times lighter).
  const ModeStep tangential = tangential_mode_step(m, dt_fraction * m.contact_time(), 2.0);
  CHECK(tangential.omega_dt == Approx(std::sqrt(3.5 * (2.0 / 7.0)) * normal.omega_dt));
  CHECK(tangential.gamma_dt == Approx(3.5 * 2.0 * normal.gamma_dt));
}

TEST_CASE("require_stable_step checks Hertz contacts where they are stiffest", "[step]") {
  const Material sticky = hertz(0.02, 0.0, 1.0);
  const ModeStep at_one = normal_mode_step(sticky, sticky.contact_time());
  const double most = at_one.largest_step_factor(); // the largest stable dt_fraction
  CHECK(message_of(sticky, 0.99 * most, 0.0).empty());
  const std::string message = message_of(sticky, 1.01 * most, 0.0);
  CHECK_THAT(message, Contains("makes the normal dashpot unstable at material.e = 0.02 (Hertz: at an impact's "
                               "deepest overlap"));
  CHECK_THAT(message, Contains(fmt::format("use engine.dt_fraction below {:.4g}", most)));
  // The default step is far inside: e = 0.7 at dt = t_c / 50.
  CHECK(message_of(hertz(0.7, 0.5, 1.0), 0.02, 0.0).empty());
  CHECK(normal_mode_step(hertz(0.7, 0.5, 1.0), 0.02 * hertz(0.7, 0.5, 1.0).contact_time()).limit_share() < 0.1);
}

TEST_CASE("ModeStep::limit_share is 1 on the limit", "[step]") {
  for (const ModeStep mode : {ModeStep{0.0, 0.7}, ModeStep{0.3, 0.9}, ModeStep{1.2, 0.01}}) {
    const double s = mode.largest_step_factor();
    CHECK(ModeStep{s * mode.omega_dt, s * mode.gamma_dt}.limit_share() == Approx(1.0));
    CHECK(ModeStep{0.99 * s * mode.omega_dt, 0.99 * s * mode.gamma_dt}.stable());
  }
  CHECK(ModeStep::of(4.0, 6.0, 0.25, 0.1).omega_dt == Approx(0.1));
  CHECK(ModeStep::of(4.0, 6.0, 0.25, 0.1).gamma_dt == Approx(0.15));
}
