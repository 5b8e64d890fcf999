#pragma once
// Vectors and the angular type of dimension D. Conventions used everywhere in bagnold:
//   x = flow direction, y = gradient direction, z = vorticity direction (3D only);
//   angular velocity is a scalar (about z) in 2D and a vector in 3D.
#include <Eigen/Core>
#include <Eigen/Geometry> // cross products

namespace bagnold {

template <int D>
using Vec = Eigen::Matrix<double, D, 1>;

template <int D>
using Mat = Eigen::Matrix<double, D, D>;

namespace detail {
template <int D>
struct AngularOf;
template <>
struct AngularOf<2> {
  using type = double;
};
template <>
struct AngularOf<3> {
  using type = Eigen::Vector3d;
};
} // namespace detail

// Angular velocity / torque / angular momentum: double in 2D, Vec<3> in 3D.
template <int D>
using Angular = typename detail::AngularOf<D>::type;

template <int D>
inline Angular<D> angular_zero() {
  if constexpr (D == 2) return 0.0;
  else return Eigen::Vector3d::Zero();
}

// r x f: a torque (its scalar z-component in 2D). In 3D the same function gives omega x r.
inline double cross(const Vec<2>& r, const Vec<2>& f) { return r.x() * f.y() - r.y() * f.x(); }
inline Eigen::Vector3d cross(const Vec<3>& a, const Vec<3>& b) { return a.cross(b); }

// omega x r in 2D: the velocity of a point at r on a disk spinning at omega about z.
inline Vec<2> cross(double omega, const Vec<2>& r) { return {-omega * r.y(), omega * r.x()}; }

// Squared norm of an angular quantity, for rotational kinetic energy.
inline double angular_norm2(double w) { return w * w; }
inline double angular_norm2(const Eigen::Vector3d& w) { return w.squaredNorm(); }

// Number of rotational degrees of freedom of a disk (1) or a sphere (3).
template <int D>
inline constexpr int rotational_dof = D == 2 ? 1 : 3;

// Volume of a D-ball of radius a (area of a disk in 2D).
template <int D>
inline double ball_volume(double a) {
  constexpr double pi = 3.14159265358979323846;
  if constexpr (D == 2) return pi * a * a;
  else return 4.0 / 3.0 * pi * a * a * a;
}

// Moment of inertia factor q in I = q m a^2: solid disk 1/2, solid sphere 2/5.
template <int D>
inline constexpr double inertia_factor = D == 2 ? 0.5 : 0.4;

} // namespace bagnold
