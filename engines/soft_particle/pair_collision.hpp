#pragma once
// One binary collision of two equal particles run through the soft engine itself (its contact loop
// and integrator), head-on or oblique: what `bagnold collide --engine soft` prints and what the
// collision tests measure.
//
// Geometry: sphere 0 moves towards sphere 1 along x; the relative velocity g = v_0 - v_1 makes the
// impact angle with the line of centres (0 = head-on) and lies in the x-y plane. The spheres first
// touch `phase` of a step after a step boundary.
#include "common/material.hpp"

namespace bagnold::soft {

struct PairCollisionSetup {
  double approach_speed = 1.0; // |g| before the collision
  double angle = 0.0;          // impact angle in radians, [0, pi/2)
  double dt_fraction = 0.02;   // dt = dt_fraction * t_c (t_c of this impact for Hertz)
  double phase = 0.0;          // [0, 1)
  int dimension = 3;
  double tangential_damping = 0.0; // Cs / C, >= 0
  // Refuse a step that makes a contact mode unstable (step_stability.hpp). Off only to measure what
  // the integrator does beyond the limit, as the tests of the limit do.
  bool check_step = true;
};

struct PairCollisionResult {
  double dt;
  double normal_speed;           // g_n before (> 0: approaching)
  double restitution_predicted;  // the material's (realised) e
  double restitution_measured;   // -g_n' / g_n
  double tangential_restitution; // beta = -g_t' / g_t of the contact point (NaN head-on)
  double spin_after;             // |w| of sphere 0 after the collision
  double contact_time_predicted; // t_c (Npb2, clamped, or Hertz elastic at this speed)
  double contact_time_measured;
  double angular_momentum_error; // |L' - L| / |L| about the origin (0 if L = 0)
  double energy_loss_fraction;   // 1 - E' / E
};

// Needs a material with a stiffness; InputError for bad setup values (named as collide's options).
PairCollisionResult simulate_pair_collision(const Material& material, const PairCollisionSetup& setup);

} // namespace bagnold::soft
