#pragma once
// One head-on collision of two equal spheres under the linear spring-dashpot law, integrated step by
// step, with the contact beginning a chosen fraction of a step after a step boundary.
//
// Integrator: velocity Verlet (kick-drift-kick). The dashpot needs the velocity at the end of the
// drift, which is not known yet; it is predicted as v_half + a_old dt/2, which keeps the scheme second
// order where the force is smooth. The force switches on and off inside a step (the dashpot jumps to
// C v at first touch), so one collision converges at first order in dt; the first-order term changes
// sign with the contact phase and averages out over phases (tests/unit/test_head_on_collision.cpp).
//
// Measured contact time: the touching and the release instants are interpolated linearly between steps
// (for the clamped law, release is where the force K delta + C delta' reaches zero).
#include <string>

#include "common/contact_laws.hpp"

namespace bagnold {

struct HeadOnCollisionSetup {
  SpringDashpot law;
  double mass = 1.0;           // of each sphere, m_p
  double radius = 0.5;
  double approach_speed = 1.0; // v_n, relative normal speed before contact
  double dt_fraction = 0.02;   // dt = dt_fraction * t_c
  double phase = 0.0;          // contact begins this fraction of a step after a step, [0, 1)
  bool clamp_attraction = false;
  int dimension = 3;
};

struct HeadOnCollisionResult {
  double dt;
  double restitution_predicted; // Npb1 (or the clamped realised value)
  double restitution_measured;
  double contact_time_predicted; // Npb2 (or the clamped value)
  double contact_time_measured;
  long steps_in_contact;
  [[nodiscard]] double restitution_error() const { return restitution_measured - restitution_predicted; }
  [[nodiscard]] double contact_time_error() const { return contact_time_measured / contact_time_predicted - 1.0; }
};

// Checks the setup (InputError naming the option) and integrates the collision.
HeadOnCollisionResult simulate_head_on_collision(const HeadOnCollisionSetup& setup);

} // namespace bagnold
