#pragma once
// Collision operators of the event-driven engine: pure functions from the pre-collision state of a
// pair at contact to the velocity and spin changes and the impulse (VALIDATION 7.1).
//
// Conventions: n = (x_i - x_j) / |x_i - x_j| is the unit normal from j to i; the relative velocity of
// the contact points is g = v_i - v_j - (a_i w_i + a_j w_j) x n (the contact point of i sits at -a_i n,
// that of j at +a_j n); g_n = (g.n) n and g_t = g - g_n. The impulse J acts on i, -J on j.
//
// Walton (1993) / Walton & Braun (1986) three-parameter model:
//   g_n' = -e g_n,        g_t' = -beta g_t,
//   beta = min(beta0, -1 + mu (1 + e) (1 + 1/q) |g_n| / |g_t|)  (CollisionLaw::tangential_restitution)
// With J = J_n + J_t the contact velocity changes by dg = J / m_eff + (a_i^2 / I_i + a_j^2 / I_j) J_t,
// so   J_n = -m_eff (1 + e) g_n,   J_t = -m_t (1 + beta) g_t,
//      1 / m_t = 1 / m_eff + a_i^2 / I_i + a_j^2 / I_j.
// For unequal pairs Walton's 1 + 1/q becomes m_eff / m_t, i.e. q_pair = 1 / (m_eff (a_i^2/I_i + a_j^2/I_j)),
// which is q for two equal spheres (I = q m a^2): m_t = m_eff q / (1 + q).
// Energy lost (exact for any impulse: dE = J.(g + g')/2):
//   dE_loss = m_eff (1 - e^2) |g_n|^2 / 2 + m_t (1 - beta^2) |g_t|^2 / 2.
#include "common/contact_laws.hpp"
#include "common/geometry.hpp"

namespace bagnold::hard {

// The pre-collision state of one partner.
template <int D>
struct CollisionBody {
  Vec<D> velocity;
  Angular<D> spin;
  double mass;
  double inertia; // moment of inertia about the centre
  double radius;
};

// What one collision does.
template <int D>
struct CollisionOutcome {
  Vec<D> impulse;                // J: momentum change of i (j receives -J)
  Vec<D> dv_i, dv_j;             // velocity changes J / m_i and -J / m_j
  Angular<D> dw_i, dw_j;         // spin changes (zero for smooth spheres)
  double normal_speed = 0.0;     // g.n before (negative when approaching)
  double tangential_speed = 0.0; // |g_t| before
  double beta = -1.0;            // tangential restitution used
  bool sliding = false;          // Coulomb-limited branch (beta < beta0)
  double energy_loss = 0.0;      // closed formula above, >= 0
};

// Smooth spheres (no tangential impulse): J = -m_eff (1 + e) (g.n) n with g = v_i - v_j.
// Inline: this is the operator of the engine's inner loop.
template <int D>
inline Vec<D> smooth_impulse(const Vec<D>& n, const Vec<D>& g, double reduced_mass, double e) {
  return (-reduced_mass * (1.0 + e) * g.dot(n)) * n;
}

// Smooth collision with the full outcome (velocity changes, energy loss).
template <int D>
CollisionOutcome<D> smooth_collision(const Vec<D>& n, const CollisionBody<D>& i, const CollisionBody<D>& j, double e);

// Rough (Walton) collision: law.e, law.mu and law.beta0; spins change.
template <int D>
CollisionOutcome<D> rough_collision(const Vec<D>& n, const CollisionBody<D>& i, const CollisionBody<D>& j,
                                    const CollisionLaw& law);

// The law of a collision the TC model makes elastic (Luding & McNamara 1998, VALIDATION 6): e = 1 and
// no tangential impulse (beta = -1), so neither normal nor tangential motion dissipates. Of the two
// non-dissipative tangential choices (beta = -1 or +1) this one also leaves the spins untouched, which
// is what a contact that repeats faster than t_c (a lasting, multi-particle contact) transmits least.
inline CollisionLaw tc_elastic_law() { return CollisionLaw{1.0, 0.0, -1.0}; }

// Contact-point relative velocity g = v_i - v_j - (a_i w_i + a_j w_j) x n.
template <int D>
Vec<D> contact_velocity(const Vec<D>& n, const CollisionBody<D>& i, const CollisionBody<D>& j);

// Kinetic energy (translational + rotational) of one body, for tests and diagnostics.
template <int D>
double kinetic_energy(const CollisionBody<D>& b) {
  return 0.5 * b.mass * b.velocity.squaredNorm() + 0.5 * b.inertia * angular_norm2(b.spin);
}

extern template CollisionOutcome<2> smooth_collision<2>(const Vec<2>&, const CollisionBody<2>&, const CollisionBody<2>&,
                                                        double);
extern template CollisionOutcome<3> smooth_collision<3>(const Vec<3>&, const CollisionBody<3>&, const CollisionBody<3>&,
                                                        double);
extern template CollisionOutcome<2> rough_collision<2>(const Vec<2>&, const CollisionBody<2>&, const CollisionBody<2>&,
                                                       const CollisionLaw&);
extern template CollisionOutcome<3> rough_collision<3>(const Vec<3>&, const CollisionBody<3>&, const CollisionBody<3>&,
                                                       const CollisionLaw&);
extern template Vec<2> contact_velocity<2>(const Vec<2>&, const CollisionBody<2>&, const CollisionBody<2>&);
extern template Vec<3> contact_velocity<3>(const Vec<3>&, const CollisionBody<3>&, const CollisionBody<3>&);

} // namespace bagnold::hard
