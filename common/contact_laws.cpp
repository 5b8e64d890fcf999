#include "common/contact_laws.hpp"

#include <algorithm>
#include <map>
#include <mutex>
#include <utility>

#include <fmt/format.h>

#include "common/errors.hpp"

namespace bagnold {

PairMass PairMass::equal(double particle_mass) {
  require_in_range("particle mass", particle_mass, Range::positive());
  return {0.5 * particle_mass};
}

PairMass PairMass::of(double m_i, double m_j) {
  require_in_range("particle mass", m_i, Range::positive());
  require_in_range("particle mass", m_j, Range::positive());
  return {m_i * m_j / (m_i + m_j)};
}

namespace {
double check_restitution(double e) { return require_in_range("material.e", e, Range::open_closed(0.0, 1.0)); }

// Decay rate beta = C / (2 m_eff) and damped frequency omega of the linear contact.
struct LinearContactRates {
  double beta;
  double omega;
};
LinearContactRates rates(const SpringDashpot& law, PairMass m) {
  const double beta = law.C / (2.0 * m.reduced);
  return {beta, std::sqrt(law.K / m.reduced - beta * beta)};
}
} // namespace

SpringDashpot SpringDashpot::from_stiffness_and_damping(double K, double C, PairMass m) {
  require_in_range("material.K", K, Range::positive());
  // 2 m_p K > C^2 for equal masses, i.e. C below critical damping 2 sqrt(m_eff K).
  const double critical = 2.0 * std::sqrt(m.reduced * K);
  if (!(C >= 0.0 && C < critical))
    throw InputError(fmt::format("material.C = {} is outside the allowed range [0, {}): at or above critical "
                                 "damping (2 m_p K <= C^2) the spheres do not rebound",
                                 C, critical));
  return {K, C};
}

SpringDashpot SpringDashpot::from_stiffness_and_restitution(double K, double e, PairMass m) {
  require_in_range("material.K", K, Range::positive());
  const double ln_e = std::log(check_restitution(e));
  // sqrt(m) sqrt(K) rather than sqrt(m K): the product can underflow in extreme units.
  // |ln e|, not -ln e: the same for e < 1, and +0 rather than -0 at e = 1 (collide had printed damping -0).
  const double C = 2.0 * std::sqrt(m.reduced) * std::sqrt(K) * std::abs(ln_e) / std::sqrt(pi * pi + ln_e * ln_e);
  return {K, C};
}

SpringDashpot SpringDashpot::from_contact_time_and_restitution(double t_c, double e, PairMass m) {
  require_in_range("material.tc", t_c, Range::positive());
  const double beta = std::abs(std::log(check_restitution(e))) / t_c; // +0, not -0, at e = 1
  const double omega = pi / t_c;
  return {m.reduced * (omega * omega + beta * beta), 2.0 * m.reduced * beta};
}

double SpringDashpot::restitution(PairMass m) const {
  const auto r = rates(*this, m);
  return std::exp(-pi * r.beta / r.omega);
}

double SpringDashpot::contact_time(PairMass m) const { return pi / rates(*this, m).omega; }

double SpringDashpot::clamped_contact_time(PairMass m) const {
  const auto r = rates(*this, m);
  // delta(t) = (v/omega) e^(-beta t) sin(omega t); the force K delta + C delta' vanishes where
  // tan(omega t) = -2 beta omega / (omega^2 - beta^2), in (pi/2, pi].
  return (pi - std::atan2(2.0 * r.beta * r.omega, r.omega * r.omega - r.beta * r.beta)) / r.omega;
}

double SpringDashpot::clamped_restitution(PairMass m) const {
  const auto r = rates(*this, m);
  const double t = clamped_contact_time(m);
  // Separation speed at the end of the force over the impact speed: -delta'(t) / v.
  return -std::exp(-r.beta * t) * (std::cos(r.omega * t) - r.beta / r.omega * std::sin(r.omega * t));
}

TangentialSpring TangentialSpring::from_ratio(double K, double ks_over_k, double mu, double Cs) {
  require_in_range("material.ks_over_k", ks_over_k, Range::non_negative());
  require_in_range("material.mu", mu, Range::non_negative());
  require_in_range("material.tangential_damping", Cs, Range::closed(0.0, 1e6));
  return {ks_over_k * K, Cs, mu};
}

double sticking_tangential_restitution(double ks_over_k, double inertia_factor) {
  return -std::cos(pi * std::sqrt((1.0 + 1.0 / inertia_factor) * ks_over_k));
}

HertzLaw HertzLaw::from_material(double youngs_modulus, double poisson_ratio, double e) {
  require_in_range("material.youngs_modulus", youngs_modulus, Range::positive());
  require_in_range("material.poisson_ratio", poisson_ratio, Range::open(-1.0, 0.5));
  const double one_side = (1.0 - poisson_ratio * poisson_ratio) / youngs_modulus;
  // Near critical damping the restitution of the scaled impact flattens out below what its integration
  // resolves (e = 1e-12 came out as 8e-8 after 27 s of root finding), and each integration of the
  // long, slow rebound takes longer: the Hertz law takes e from 1e-3 (1 s to find).
  if (check_restitution(e) < hertz_least_restitution)
    throw InputError(fmt::format("material.e = {} with material.law = hertz: allowed: [{}, 1] (below it the "
                                 "damping of the Hertz law cannot be found from e; the linear law takes any e)",
                                 e, hertz_least_restitution));
  return {1.0 / (2.0 * one_side), damping_for_restitution(e)};
}

double HertzLaw::stiffness(double effective_radius) const {
  return 4.0 / 3.0 * effective_modulus * std::sqrt(effective_radius);
}

double HertzLaw::max_overlap(PairMass m, double effective_radius, double impact_speed) const {
  // Energy balance m_eff v^2 / 2 = (2/5) k_H delta_max^(5/2).
  return std::pow(
      15.0 * m.reduced * impact_speed * impact_speed / (16.0 * effective_modulus * std::sqrt(effective_radius)), 0.4);
}

double HertzLaw::elastic_contact_time(PairMass m, double effective_radius, double impact_speed) const {
  return 2.9432 * max_overlap(m, effective_radius, impact_speed) / impact_speed;
}

double HertzLaw::normal_force(double overlap, double approach_rate, PairMass m, double effective_radius) const {
  const double k = stiffness(effective_radius);
  const double root_quarter = std::sqrt(std::sqrt(overlap));
  return k * overlap * std::sqrt(overlap) + damping * std::sqrt(m.reduced * k) * root_quarter * approach_rate;
}

namespace {
// A Material with the Hertz law needs its damping (and, clamped, its realised restitution): some ten
// integrations of the scaled impact of 160000 steps each, 9 ms apiece. A case is built several times
// (checked, run, a study's calibration and summaries, threads of a study at once), so the answers are
// kept; a run uses one or two restitutions.
class HertzMemo {
public:
  template <class F>
  double get(double key, int kind, F&& compute) {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      if (const auto it = values_.find({key, kind}); it != values_.end()) return it->second;
    }
    const double value = compute(); // outside the lock: two threads may both compute it, alike
    const std::lock_guard<std::mutex> lock(mutex_);
    if (values_.size() >= 4096) values_.clear();
    values_.emplace(std::pair{key, kind}, value);
    return value;
  }

private:
  std::mutex mutex_;
  std::map<std::pair<double, int>, double> values_;
};

HertzMemo& hertz_memo() {
  static HertzMemo memo;
  return memo;
}
} // namespace

ScaledHertzImpact integrate_scaled_hertz_impact(double damping, bool clamp_attraction) {
  // RK4 on x'' = -x^(3/2) - damping x^(1/4) x' from x = 0, x' = 1 until x returns to zero. The scaled
  // contact lasts about 3.2; a step of 2e-5 keeps the restitution accurate to ~1e-8.
  auto accel = [damping](double x, double u) {
    const double xp = std::max(x, 0.0);
    return -xp * std::sqrt(xp) - damping * std::sqrt(std::sqrt(xp)) * u;
  };
  // The contact criterion: overlap, or for the clamped law the repulsive force (-accel).
  const double h = 2e-5;
  double x = 0.0, u = 1.0, t = 0.0;
  for (int step = 0; step < 5'000'000; ++step) {
    const double k1x = u, k1u = accel(x, u);
    const double k2x = u + 0.5 * h * k1u, k2u = accel(x + 0.5 * h * k1x, u + 0.5 * h * k1u);
    const double k3x = u + 0.5 * h * k2u, k3u = accel(x + 0.5 * h * k2x, u + 0.5 * h * k2u);
    const double k4x = u + h * k3u, k4u = accel(x + h * k3x, u + h * k3u);
    const double x_new = x + h / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x);
    const double u_new = u + h / 6.0 * (k1u + 2 * k2u + 2 * k3u + k4u);
    const double now = clamp_attraction ? -accel(x_new, u_new) : x_new;
    if ((now <= 0.0 || x_new <= 0.0) && step > 0) {
      // Linear interpolation of the crossing inside the last step.
      const double before = clamp_attraction ? -accel(x, u) : x;
      const double f = before / (before - now);
      return {-(u + f * (u_new - u)), t + f * h};
    }
    x = x_new;
    u = u_new;
    t += h;
  }
  return {0.0, t}; // over-damped: never separates
}

double HertzLaw::restitution(bool clamp_attraction) const {
  return hertz_memo().get(damping, clamp_attraction ? 2 : 1, [this, clamp_attraction] {
    return integrate_scaled_hertz_impact(damping, clamp_attraction).restitution;
  });
}

double HertzLaw::damping_for_restitution(double e) {
  check_restitution(e);
  if (e == 1.0) return 0.0;
  return hertz_memo().get(e, 0, [e] {
    // restitution(damping) decreases monotonically from 1 at damping 0: bracket, then regula falsi
    // with the Illinois rule (the retained end's value halved when an end is kept twice), which
    // reaches the bisection's 1e-13 in some ten integrations instead of forty-five. The damping differs
    // from the bisection's (before 2026-12-18) by 1e-13 to 1e-9 relative, so a Hertz run continued from
    // an older checkpoint is not bit for bit the older uninterrupted run.
    double lo = 0.0, hi = 1.0;
    double f_lo = 1.0 - e, f_hi = integrate_scaled_hertz_impact(hi).restitution - e;
    while (f_hi > 0.0) {
      lo = hi;
      f_lo = f_hi;
      hi *= 2.0;
      f_hi = integrate_scaled_hertz_impact(hi).restitution - e;
    }
    // Where the restitution is too small for the integration to resolve its differences (e below about
    // 1e-6), false position stalls: a bisection step whenever two steps have not halved the bracket
    // keeps the bisection's pace as the worst case.
    int kept = 0; // +1: lo kept last time, -1: hi kept
    double width_two_ago = hi - lo;
    for (int it = 0; it < 200 && hi - lo > 1e-13 * hi; ++it) {
      const bool bisect = it % 2 == 1 && hi - lo > 0.5 * width_two_ago;
      if (it % 2 == 1) width_two_ago = hi - lo;
      double mid = bisect ? 0.5 * (lo + hi) : (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
      if (!(mid > lo && mid < hi)) mid = 0.5 * (lo + hi);
      const double f_mid = integrate_scaled_hertz_impact(mid).restitution - e;
      if (f_mid == 0.0) return mid;
      if (f_mid > 0.0) {
        lo = mid;
        f_lo = f_mid;
        if (kept == -1) f_hi *= 0.5;
        kept = -1;
      } else {
        hi = mid;
        f_hi = f_mid;
        if (kept == 1) f_lo *= 0.5;
        kept = 1;
      }
    }
    return 0.5 * (lo + hi);
  });
}

CollisionLaw CollisionLaw::smooth(double e) { return rough(e, 0.0, -1.0); }

CollisionLaw CollisionLaw::rough(double e, double mu, double beta0) {
  check_restitution(e);
  require_in_range("material.mu", mu, Range::non_negative());
  require_in_range("material.beta0", beta0, Range::closed(-1.0, 1.0));
  return {e, mu, beta0};
}

double CollisionLaw::tangential_restitution(double normal_speed, double tangential_speed, double inertia_factor) const {
  if (tangential_speed == 0.0) return beta0;
  const double sliding =
      -1.0 + mu * (1.0 + e) * (1.0 + 1.0 / inertia_factor) * std::abs(normal_speed) / std::abs(tangential_speed);
  return std::min(beta0, sliding);
}

} // namespace bagnold
