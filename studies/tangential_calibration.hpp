#pragma once
// Walton's beta0 for the hard limit, measured on the soft law itself.
//
// The closed form beta0 = -cos(omega_t t_c) is exact only while a contact sticks throughout (small
// impact angles). The Cundall-Strack spring slips gradually as the angle grows, and so loses more
// tangential energy than Walton's model, whose switch from sticking to sliding is sharp: for e = 0.7,
// mu = 0.5, Ks/K = 2/7 the soft beta falls from 1.00 at 5 degrees to 0.87 at 50 degrees while
// Walton's stays at 0.9998. The calibrated beta0 is the one for which Walton's model loses the same
// tangential energy as the soft law, averaged over impact angles with the weight of a uniform flux of
// impact parameters (sin psi cos psi in 3D, cos psi in 2D): one oblique `collide` sweep per material.
#include <vector>

#include "common/material.hpp"

namespace bagnold::studies {

struct ObliqueSample {
  double angle;                   // impact angle psi in radians (0 = head-on)
  double beta_soft;               // -g_t'/g_t of the contact point, mean over contact phases
  double beta_walton_closed_form; // Walton's model with the closed-form beta0
};

struct TangentialCalibration {
  double beta0_closed_form = 0.0; // Material::sticking_tangential_restitution()
  double beta0 = 0.0;             // calibrated (see above); -1 for a smooth material
  double loss_soft = 0.0;         // the weighted tangential loss <(1 - beta^2) sin^2 psi> of the soft law
  double loss_closed_form = 0.0;  // the same for Walton's model with the closed-form beta0
  std::vector<ObliqueSample> samples;
};

// Needs a material with a stiffness. Impacts at gammadot d (the speed scale of the flow), at the
// soft engine's time step dt_fraction t_c, with the soft cases' tangential dashpot (Cs / C).
TangentialCalibration calibrate_tangential_restitution(const Material& material, double dt_fraction,
                                                       double tangential_damping = 0.0);

} // namespace bagnold::studies
