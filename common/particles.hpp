#pragma once
// ParticleSet<D>: structure-of-arrays storage of the particles of one simulation.
// Masses and moments of inertia follow from radius and material density:
//   3D solid sphere  m = rho_p (4/3) pi a^3, I = (2/5) m a^2;
//   2D solid disk    m = rho_p pi a^2 (rho_p is a mass per unit area), I = (1/2) m a^2.
#include <cstddef>
#include <vector>

#include "common/geometry.hpp"

namespace bagnold {

template <int D>
class ParticleSet {
public:
  // Appends one particle and returns its index.
  std::size_t add(const Vec<D>& x, const Vec<D>& v, double radius, double density);

  [[nodiscard]] std::size_t size() const { return position.size(); }
  [[nodiscard]] bool empty() const { return position.empty(); }
  void reserve(std::size_t n);
  void clear();

  // Sum of particle volumes (areas in 2D).
  [[nodiscard]] double solid_volume() const;
  [[nodiscard]] double total_mass() const;
  // Mass-weighted mean velocity.
  [[nodiscard]] Vec<D> mean_velocity() const;

  // Sets radius i (and so mass and inertia) at the given density.
  void set_radius(std::size_t i, double radius, double density);

  std::vector<Vec<D>> position;
  std::vector<Vec<D>> velocity;
  std::vector<Angular<D>> spin; // angular velocity
  std::vector<double> radius;
  std::vector<double> mass;
  std::vector<double> inertia; // moment of inertia about the centre
};

extern template class ParticleSet<2>;
extern template class ParticleSet<3>;

} // namespace bagnold
