#include "common/step_stability.hpp"

#include <cmath>

#include <fmt/format.h>

#include "common/errors.hpp"

namespace bagnold {

double explicit_dashpot_limit(double omega_dt) { return 0.5 - 0.125 * omega_dt * omega_dt; }

double ModeStep::largest_step_factor() const {
  // The positive root of (w^2 / 8) s^2 + g s - 1/2 = 0, written without cancellation or overflow.
  return 1.0 / (gamma_dt + std::hypot(gamma_dt, 0.5 * omega_dt));
}

ModeStep normal_mode_step(const Material& m, double dt) {
  const double reduced = m.reference_pair().reduced;
  const SpringDashpot& law = m.normal_law();
  return {std::sqrt(law.K / reduced) * dt, law.C / reduced * dt};
}

ModeStep tangential_mode_step(const Material& m, double dt, double tangential_damping) {
  const double reduced = m.reference_pair().reduced;
  const double contact_point = 1.0 + 1.0 / m.inertia_factor();
  const double Ks = m.tangential_law().Ks;
  const double Cs = tangential_damping * m.normal_law().C;
  return {std::sqrt(contact_point * Ks / reduced) * dt, contact_point * Cs / reduced * dt};
}

void require_stable_step(const Material& m, double dt_fraction, double tangential_damping,
                         const StepInputNames& names) {
  const double dt = dt_fraction * m.contact_time();
  const ModeStep normal = normal_mode_step(m, dt);
  if (!normal.stable())
    throw InputError(fmt::format(
        "{} = {} makes the normal dashpot unstable at {} = {} (C dt / m_eff = {:.4g}, at or above the explicit "
        "step's limit 1/2 - (omega dt)^2 / 8 = {:.4g}): use {} below {:.4g}",
        names.dt_fraction, dt_fraction, names.restitution, m.input().restitution, normal.gamma_dt, normal.limit(),
        names.dt_fraction, dt_fraction * normal.largest_step_factor()));
  // Without friction the tangential force is capped at zero: no tangential mode.
  if (m.input().friction == 0.0) return;
  const ModeStep tangential = tangential_mode_step(m, dt, tangential_damping);
  if (tangential.stable()) return;
  // The ways out: a shorter step (unless it would be below the smallest dt_fraction a case takes), a
  // softer tangential spring (while the dashpot alone is below the limit: g_t < 1/2), a weaker dashpot.
  const double step_most = dt_fraction * tangential.largest_step_factor();
  const std::string step_advice =
      step_most >= 1e-6 ? fmt::format("{} below {:.4g}", names.dt_fraction, step_most) : std::string();
  const auto either = [&](const std::string& first) {
    if (first.empty()) return step_advice.empty() ? std::string("no stable step: lower both") : step_advice;
    return step_advice.empty() ? first : first + " or " + step_advice;
  };
  if (tangential.limit() <= 0.0) {
    // omega_t dt >= 2: the tangential spring alone is beyond velocity Verlet's limit.
    const double ks_most = tangential.gamma_dt < 0.5 ? m.input().ks_over_k * 8.0 * (0.5 - tangential.gamma_dt) /
                                                           (tangential.omega_dt * tangential.omega_dt)
                                                     : 0.0;
    throw InputError(
        fmt::format("{} = {} makes the tangential spring unstable at {} = {} (omega_t dt = {:.4g}, at "
                    "least 2): use {}",
                    names.ks_over_k, m.input().ks_over_k, names.dt_fraction, dt_fraction, tangential.omega_dt,
                    either(ks_most > 0.0 ? fmt::format("{} below {:.4g}", names.ks_over_k, ks_most) : std::string())));
  }
  const double damping_most = tangential_damping * (tangential.limit() / tangential.gamma_dt);
  throw InputError(fmt::format(
      "{} = {} makes the tangential dashpot unstable at {} = {} ((1 + 1/q) Cs dt / m_eff = {:.4g}, at or above the "
      "explicit step's limit 1/2 - (omega_t dt)^2 / 8 = {:.4g}): use {}",
      names.tangential_damping, tangential_damping, names.dt_fraction, dt_fraction, tangential.gamma_dt,
      tangential.limit(), either(fmt::format("{} below {:.4g}", names.tangential_damping, damping_most))));
}

} // namespace bagnold
