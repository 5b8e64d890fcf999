#include "engines/hard_particle/collision_operators.hpp"

#include <cmath>

namespace bagnold::hard {

namespace {
double reduced_mass(double m_i, double m_j) { return m_i * m_j / (m_i + m_j); }
} // namespace

template <int D>
Vec<D> contact_velocity(const Vec<D>& n, const CollisionBody<D>& i, const CollisionBody<D>& j) {
  const Angular<D> w = i.radius * i.spin + j.radius * j.spin;
  return i.velocity - j.velocity - cross(w, n);
}

template <int D>
CollisionOutcome<D> smooth_collision(const Vec<D>& n, const CollisionBody<D>& i, const CollisionBody<D>& j, double e) {
  CollisionOutcome<D> out;
  const double m_eff = reduced_mass(i.mass, j.mass);
  const Vec<D> g = i.velocity - j.velocity;
  out.normal_speed = g.dot(n);
  out.tangential_speed = (g - out.normal_speed * n).norm();
  out.impulse = smooth_impulse<D>(n, g, m_eff, e);
  out.dv_i = out.impulse / i.mass;
  out.dv_j = -out.impulse / j.mass;
  out.dw_i = angular_zero<D>();
  out.dw_j = angular_zero<D>();
  out.energy_loss = 0.5 * m_eff * (1.0 - e * e) * out.normal_speed * out.normal_speed;
  return out;
}

template <int D>
CollisionOutcome<D> rough_collision(const Vec<D>& n, const CollisionBody<D>& i, const CollisionBody<D>& j,
                                    const CollisionLaw& law) {
  CollisionOutcome<D> out;
  const double m_eff = reduced_mass(i.mass, j.mass);
  const double lever = i.radius * i.radius / i.inertia + j.radius * j.radius / j.inertia; // a^2 / I summed
  const double m_t = 1.0 / (1.0 / m_eff + lever);
  const double q_pair = 1.0 / (m_eff * lever); // Walton's q for this pair (q for equal spheres)

  const Vec<D> g = contact_velocity<D>(n, i, j);
  const double gn = g.dot(n);
  const Vec<D> gt = g - gn * n;
  out.normal_speed = gn;
  out.tangential_speed = gt.norm();
  out.beta = law.tangential_restitution(gn, out.tangential_speed, q_pair);
  out.sliding = out.beta < law.beta0;

  const Vec<D> Jn = (-m_eff * (1.0 + law.e) * gn) * n;
  const Vec<D> Jt = (-m_t * (1.0 + out.beta)) * gt;
  out.impulse = Jn + Jt;
  out.dv_i = out.impulse / i.mass;
  out.dv_j = -out.impulse / j.mass;
  // Torques about the centres: i is pushed at -a_i n, j (by -J) at +a_j n.
  const Angular<D> n_cross_J = cross(n, out.impulse);
  out.dw_i = (-i.radius / i.inertia) * n_cross_J;
  out.dw_j = (-j.radius / j.inertia) * n_cross_J;
  out.energy_loss = 0.5 * m_eff * (1.0 - law.e * law.e) * gn * gn +
                    0.5 * m_t * (1.0 - out.beta * out.beta) * out.tangential_speed * out.tangential_speed;
  return out;
}

template Vec<2> contact_velocity<2>(const Vec<2>&, const CollisionBody<2>&, const CollisionBody<2>&);
template Vec<3> contact_velocity<3>(const Vec<3>&, const CollisionBody<3>&, const CollisionBody<3>&);
template CollisionOutcome<2> smooth_collision<2>(const Vec<2>&, const CollisionBody<2>&, const CollisionBody<2>&,
                                                 double);
template CollisionOutcome<3> smooth_collision<3>(const Vec<3>&, const CollisionBody<3>&, const CollisionBody<3>&,
                                                 double);
template CollisionOutcome<2> rough_collision<2>(const Vec<2>&, const CollisionBody<2>&, const CollisionBody<2>&,
                                                const CollisionLaw&);
template CollisionOutcome<3> rough_collision<3>(const Vec<3>&, const CollisionBody<3>&, const CollisionBody<3>&,
                                                const CollisionLaw&);

} // namespace bagnold::hard
