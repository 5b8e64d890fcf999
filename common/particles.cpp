#include "common/particles.hpp"

namespace bagnold {

template <int D>
std::size_t ParticleSet<D>::add(const Vec<D>& x, const Vec<D>& v, double r, double density) {
  position.push_back(x);
  velocity.push_back(v);
  spin.push_back(angular_zero<D>());
  radius.push_back(0.0);
  mass.push_back(0.0);
  inertia.push_back(0.0);
  set_radius(size() - 1, r, density);
  return size() - 1;
}

template <int D>
void ParticleSet<D>::set_radius(std::size_t i, double r, double density) {
  radius[i] = r;
  mass[i] = density * ball_volume<D>(r);
  inertia[i] = inertia_factor<D> * mass[i] * r * r;
}

template <int D>
void ParticleSet<D>::reserve(std::size_t n) {
  position.reserve(n);
  velocity.reserve(n);
  spin.reserve(n);
  radius.reserve(n);
  mass.reserve(n);
  inertia.reserve(n);
}

template <int D>
void ParticleSet<D>::clear() {
  position.clear();
  velocity.clear();
  spin.clear();
  radius.clear();
  mass.clear();
  inertia.clear();
}

template <int D>
double ParticleSet<D>::solid_volume() const {
  double v = 0.0;
  for (double a : radius) v += ball_volume<D>(a);
  return v;
}

template <int D>
double ParticleSet<D>::total_mass() const {
  double m = 0.0;
  for (double mi : mass) m += mi;
  return m;
}

template <int D>
Vec<D> ParticleSet<D>::mean_velocity() const {
  Vec<D> p = Vec<D>::Zero();
  for (std::size_t i = 0; i < size(); ++i) p += mass[i] * velocity[i];
  return size() ? Vec<D>(p / total_mass()) : Vec<D>(Vec<D>::Zero());
}

template class ParticleSet<2>;
template class ParticleSet<3>;

} // namespace bagnold
