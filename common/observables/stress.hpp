#pragma once
// Stress tensor accumulator that both engines feed (VALIDATION 8.3).
//
//   P = (1 / (V T)) [ integral over the window of sum_i m_i C_i (x) C_i dt      kinetic
//                   + integral of sum_contacts r_ij (x) f_ij dt                   soft contacts
//                   + sum_collisions r_ij (x) dp_i ]                              hard collisions
//
// P is the pressure tensor (positive in compression); C = v - gammadot y e_x is the peculiar velocity
// with wrapped y; r_ij = x_i - x_j (minimum image) and f_ij, dp_i act on i. Reported quantities:
//   pressure p = tr(P) / D, shear stress tau = -(P_xy + P_yx)/2 (positive for u_x = gammadot y; with
//   friction the contact virial is not symmetric at every instant, only on average),
//   first normal-stress difference N1 = P_yy - P_xx (sigma_xx - sigma_yy with sigma = -P),
//   second N2 = P_zz - P_yy (3D; 0 in 2D).
// A soft engine sampling instantaneous stress uses weight 1 and duration 1; an event-driven engine
// integrates over free flights (free_flight_kinetic_integral) and divides by the elapsed time.
#include "common/geometry.hpp"

namespace bagnold {

template <int D>
struct StressSample {
  Mat<D> kinetic = Mat<D>::Zero();
  Mat<D> contact = Mat<D>::Zero(); // contact virial or collisional transfer

  [[nodiscard]] Mat<D> total() const { return kinetic + contact; }
  [[nodiscard]] double pressure() const { return total().trace() / D; }
  [[nodiscard]] double kinetic_pressure() const { return kinetic.trace() / D; }
  [[nodiscard]] double contact_pressure() const { return contact.trace() / D; }
  [[nodiscard]] double shear_stress() const {
    const Mat<D> p = total();
    return -0.5 * (p(0, 1) + p(1, 0));
  }
  [[nodiscard]] double first_normal_difference() const { return total()(1, 1) - total()(0, 0); }
  [[nodiscard]] double second_normal_difference() const {
    if constexpr (D == 3) return total()(2, 2) - total()(1, 1);
    else return 0.0;
  }
};

template <int D>
class StressAccumulator {
public:
  // m C (x) C held for `weight` (time, or 1 for an instantaneous sample).
  void add_kinetic(double mass, const Vec<D>& peculiar_velocity, double weight = 1.0) {
    kinetic_ += weight * mass * peculiar_velocity * peculiar_velocity.transpose();
  }
  // A precomputed time integral of sum m C (x) C (see free_flight_kinetic_integral).
  void add_kinetic_integral(const Mat<D>& integral) { kinetic_ += integral; }
  // Contact force f_ij on i from j at branch vector r_ij = x_i - x_j, held for `weight`.
  void add_contact_force(const Vec<D>& r_ij, const Vec<D>& f_ij, double weight = 1.0) {
    contact_ += weight * r_ij * f_ij.transpose();
  }
  // Momentum dp_i given to i by an instantaneous collision with j at r_ij = x_i - x_j.
  void add_collision_impulse(const Vec<D>& r_ij, const Vec<D>& dp_i) { contact_ += r_ij * dp_i.transpose(); }

  // The stress over the window (volume V, duration T); then starts a new window.
  StressSample<D> finish(double volume, double duration);
  // Drops what the window holds and starts a new one.
  void clear() {
    kinetic_.setZero();
    contact_.setZero();
  }

private:
  Mat<D> kinetic_ = Mat<D>::Zero();
  Mat<D> contact_ = Mat<D>::Zero();
};

// Exact integral of m C(t) (x) C(t) over a free flight of length dt under shear: with the particle at
// wrapped height y moving at v_y, C_x drifts as C_x(t) = C_x(0) - gammadot v_y t while v is constant.
template <int D>
Mat<D> free_flight_kinetic_integral(double mass, const Vec<D>& peculiar_velocity, double velocity_y, double shear_rate,
                                    double dt);

extern template class StressAccumulator<2>;
extern template class StressAccumulator<3>;

} // namespace bagnold
