#include "common/step_stability.hpp"

#include <cmath>
#include <string>

#include <fmt/format.h>

#include "common/errors.hpp"

namespace bagnold {

double explicit_dashpot_limit(double omega_dt) { return 0.5 - 0.125 * omega_dt * omega_dt; }

double ModeStep::largest_step_factor() const {
  // The positive root of (w^2 / 8) s^2 + g s - 1/2 = 0, written without cancellation or overflow.
  return 1.0 / (gamma_dt + std::hypot(gamma_dt, 0.5 * omega_dt));
}

ModeStep ModeStep::of(double stiffness, double damping, double inverse_mass, double dt) {
  return {std::sqrt(stiffness * inverse_mass) * dt, damping * inverse_mass * dt};
}

double ModeStep::limit_share() const { return (gamma_dt + 0.125 * omega_dt * omega_dt) / 0.5; }

void keep_stiffer(ModeStep& kept, const ModeStep& seen) {
  const double kept_share = kept.limit_share();
  if (std::isnan(kept_share)) return;
  const double seen_share = seen.limit_share();
  if (std::isnan(seen_share) || seen_share > kept_share) kept = seen;
}

namespace {
// The reference pair's normal stiffness dF/d(delta) and dashpot coefficient where they are largest:
// the linear law's K and C throughout a contact; the Hertz law's 3/2 k_H sqrt(delta) and
// alpha sqrt(m_eff k_H) delta^(1/4) (contact_model.hpp) at the deepest overlap of an impact at the
// reference speed, both growing with the overlap.
struct StiffestContact {
  double stiffness;
  double damping;
};

StiffestContact stiffest_contact(const Material& m) {
  const PairMass pair = m.reference_pair();
  if (!m.hertz_law()) return {m.normal_law().K, m.normal_law().C};
  const HertzLaw& h = *m.hertz_law();
  const double R = 0.25 * m.diameter(); // R* of two spheres of diameter d
  const double k = h.stiffness(R);
  const double delta = h.max_overlap(pair, R, m.reference_impact_speed());
  return {1.5 * k * std::sqrt(delta), h.damping * std::sqrt(pair.reduced * k) * std::sqrt(std::sqrt(delta))};
}
} // namespace

ModeStep normal_mode_step(const Material& m, double dt) {
  const StiffestContact c = stiffest_contact(m);
  return ModeStep::of(c.stiffness, c.damping, 1.0 / m.reference_pair().reduced, dt);
}

ModeStep tangential_mode_step(const Material& m, double dt, double tangential_damping) {
  const StiffestContact c = stiffest_contact(m);
  // The contact point's inverse mass, (1 + 1/q) / m_eff; Ks = ks_over_k dF/d(delta) for both laws.
  const double contact_point = (1.0 + 1.0 / m.inertia_factor()) / m.reference_pair().reduced;
  return ModeStep::of(m.input().ks_over_k * c.stiffness, tangential_damping * c.damping, contact_point, dt);
}

void require_stable_step(const Material& m, double dt_fraction, double tangential_damping,
                         const StepInputNames& names) {
  const double dt = dt_fraction * m.contact_time();
  // Hertz contacts are checked where they are stiffest, which the messages say.
  const std::string where = m.hertz_law() ? " (Hertz: at an impact's deepest overlap, where it is stiffest)" : "";
  const ModeStep normal = normal_mode_step(m, dt);
  if (!normal.stable())
    throw InputError(fmt::format(
        "{} = {} makes the normal dashpot unstable at {} = {}{} (C dt / m_eff = {:.4g}, at or above the explicit "
        "step's limit 1/2 - (omega dt)^2 / 8 = {:.4g}): use {} below {:.4g}",
        names.dt_fraction, dt_fraction, names.restitution, m.input().restitution, where, normal.gamma_dt,
        normal.limit(), names.dt_fraction, dt_fraction * normal.largest_step_factor()));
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
        fmt::format("{} = {} makes the tangential spring unstable at {} = {}{} (omega_t dt = {:.4g}, at "
                    "least 2): use {}",
                    names.ks_over_k, m.input().ks_over_k, names.dt_fraction, dt_fraction, where, tangential.omega_dt,
                    either(ks_most > 0.0 ? fmt::format("{} below {:.4g}", names.ks_over_k, ks_most) : std::string())));
  }
  const double damping_most = tangential_damping * (tangential.limit() / tangential.gamma_dt);
  throw InputError(fmt::format(
      "{} = {} makes the tangential dashpot unstable at {} = {}{} ((1 + 1/q) Cs dt / m_eff = {:.4g}, at or above "
      "the explicit step's limit 1/2 - (omega_t dt)^2 / 8 = {:.4g}): use {}",
      names.tangential_damping, tangential_damping, names.dt_fraction, dt_fraction, where, tangential.gamma_dt,
      tangential.limit(), either(fmt::format("{} below {:.4g}", names.tangential_damping, damping_most))));
}

} // namespace bagnold
