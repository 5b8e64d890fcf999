#pragma once
// Granular temperature per unit mass (VALIDATION 0): T = sum_i m_i |C_i|^2 / (D sum_i m_i) with the
// peculiar velocity C = v - gammadot y e_x, so that the kinetic pressure is rho_p nu T. The
// rotational temperature uses the rotational degrees of freedom: sum_i I_i |w_i|^2 / (f_rot sum_i m_i),
// f_rot = 1 for disks, 3 for spheres.
#include "common/box.hpp"
#include "common/particles.hpp"

namespace bagnold {

template <int D>
double translational_temperature(const ParticleSet<D>& p, const Box<D>& box) {
  double sum = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    sum += p.mass[i] * box.peculiar_velocity(p.position[i], p.velocity[i]).squaredNorm();
  return p.empty() ? 0.0 : sum / (D * p.total_mass());
}

template <int D>
double rotational_temperature(const ParticleSet<D>& p) {
  double sum = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) sum += p.inertia[i] * angular_norm2(p.spin[i]);
  return p.empty() ? 0.0 : sum / (rotational_dof<D> * p.total_mass());
}

} // namespace bagnold
