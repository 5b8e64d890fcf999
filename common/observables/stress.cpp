#include "common/observables/stress.hpp"

namespace bagnold {

template <int D>
StressSample<D> StressAccumulator<D>::finish(double volume, double duration) {
  StressSample<D> s;
  const double scale = 1.0 / (volume * duration);
  s.kinetic = kinetic_ * scale;
  s.contact = contact_ * scale;
  kinetic_.setZero();
  contact_.setZero();
  return s;
}

template <int D>
Mat<D> free_flight_kinetic_integral(double mass, const Vec<D>& c0, double velocity_y, double shear_rate, double dt) {
  // C(t) = c0 + b t with b = -gammadot v_y e_x: integral = c0c0 dt + (c0 b + b c0) dt^2/2 + b b dt^3/3.
  Vec<D> b = Vec<D>::Zero();
  b.x() = -shear_rate * velocity_y;
  const Mat<D> cb = c0 * b.transpose();
  return mass * (c0 * c0.transpose() * dt + (cb + cb.transpose()) * (0.5 * dt * dt) +
                 b * b.transpose() * (dt * dt * dt / 3.0));
}

template class StressAccumulator<2>;
template class StressAccumulator<3>;
template Mat<2> free_flight_kinetic_integral<2>(double, const Vec<2>&, double, double, double);
template Mat<3> free_flight_kinetic_integral<3>(double, const Vec<3>&, double, double, double);

} // namespace bagnold
