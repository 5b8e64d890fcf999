#pragma once
// Whether the soft engine's time step can integrate a linear contact at all.
//
// The engine steps every contact mode x'' = -omega^2 x - gamma x' by velocity Verlet, the dashpot
// reading the velocity predicted for the end of the drift, v_(n+1/2) + (2 a_n - a_(n-1)) dt / 2
// (soft_engine.hpp). With w = omega dt and g = gamma dt the step's characteristic polynomial is
//   (z - 1)^2 (z^2 + g z - g/2) + w^2 z^3 + g z^2 (z - 1) = 0,
// whose roots stay inside the unit circle while g < 1/2 - w^2/8; at that bound a root leaves it at
// z = -1, a force that flips sign every step and grows (for w < 2; at w >= 2 the spring alone is
// beyond Verlet's limit). Beyond it a run does not fail: it makes energy (a restitution of 3 at
// e = 0.001, or a negative dissipation in shear) and reports it as a result.
//
// The pair with the fastest modes is the reference pair of the material (a run scales its step with
// the lightest particles, so their pair is the reference pair in the units of the step). Its modes:
//   normal      omega^2 = K / m_eff,              gamma = C / m_eff
//   tangential  omega^2 = (1 + 1/q) Ks / m_eff,   gamma = (1 + 1/q) Cs / m_eff   (the contact point,
//               whose inverse mass 1/m_i + 1/m_j + a_i^2/I_i + a_j^2/I_j is (1 + 1/q) / m_eff, I = q m a^2)
// Hertz contacts (contact_model.hpp) stiffen and damp more as they deepen: their modes, with the tangent
// stiffness dF/d(delta) = 3/2 k_H sqrt(delta) in place of K and the dashpot alpha sqrt(m_eff k_H) delta^(1/4)
// in place of C, are checked at the deepest overlap of an impact at the reference speed
// (Material::reference_impact_speed). There omega t_c = 4.03 and gamma / omega = alpha / sqrt(3/2) whatever
// the speed, so the check depends on dt_fraction and e alone; a faster impact goes deeper, with modes
// faster by (speed ratio)^(1/5), which the engine measures at its samples (SoftSample::stiffest_*).
// A particle in several contacts has faster collective modes than one pair (up to about its number of
// contacts times): the bound is the two-body one, so stay well inside it.
#include <string_view>

#include "common/material.hpp"

namespace bagnold {

// 1/2 - (omega dt)^2 / 8: the largest stable gamma dt at this omega dt (negative from omega dt = 2).
double explicit_dashpot_limit(double omega_dt);

struct ModeStep {
  double omega_dt = 0.0;
  double gamma_dt = 0.0;
  // The mode of a contact with this stiffness (force per overlap) and dashpot (force per approach
  // rate) on a body of this inverse mass.
  static ModeStep of(double stiffness, double damping, double inverse_mass, double dt);
  // (gamma dt + (omega dt)^2 / 8) / (1/2): the share of the stability limit the step takes; stable below 1.
  [[nodiscard]] double limit_share() const;
  [[nodiscard]] double limit() const { return explicit_dashpot_limit(omega_dt); }
  [[nodiscard]] bool stable() const { return gamma_dt < limit(); }
  // The factor s by which dt may be multiplied and stay stable: s g < 1/2 - s^2 w^2 / 8.
  [[nodiscard]] double largest_step_factor() const;
};

// Keeps in `kept` the mode that takes the larger share of the limit. A NaN mode (a state gone
// non-finite) counts as the stiffest of all and stays.
void keep_stiffer(ModeStep& kept, const ModeStep& seen);

// The reference pair's modes at step dt (a material with a stiffness; Cs = tangential_damping times the
// pair's normal dashpot, as the soft engine sets it; Hertz: at the reference impact's deepest overlap).
ModeStep normal_mode_step(const Material& m, double dt);
ModeStep tangential_mode_step(const Material& m, double dt, double tangential_damping);

// How the caller's inputs are called in messages (case keys or command-line options).
struct StepInputNames {
  std::string_view dt_fraction;
  std::string_view restitution;
  std::string_view tangential_damping;
  std::string_view ks_over_k;
};

// InputError, naming the inputs and the values that would be stable, when dt = dt_fraction * t_c
// (t_c the material's contact time) makes the reference pair's normal mode, or with friction its
// tangential mode, unstable (Hertz: at the reference impact's deepest overlap).
void require_stable_step(const Material& m, double dt_fraction, double tangential_damping, const StepInputNames& names);

} // namespace bagnold
