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
  [[nodiscard]] double limit() const { return explicit_dashpot_limit(omega_dt); }
  [[nodiscard]] bool stable() const { return gamma_dt < limit(); }
  // The factor s by which dt may be multiplied and stay stable: s g < 1/2 - s^2 w^2 / 8.
  [[nodiscard]] double largest_step_factor() const;
};

// The reference pair's modes at step dt (a linear-law material with a stiffness; Cs = tangential_damping
// times the pair's normal dashpot C, as the soft engine sets it).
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
// tangential mode, unstable. Linear law only: the Hertz law's rates grow with the overlap and are not
// checked here.
void require_stable_step(const Material& m, double dt_fraction, double tangential_damping, const StepInputNames& names);

} // namespace bagnold
