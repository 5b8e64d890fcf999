#pragma once
// Prediction: when the next event of a particle in free flight happens (DESIGN 4: prediction is
// separate from execution and from the calendar). Pure functions of positions and velocities.
#include <cmath>

#include "common/box.hpp"
#include "engines/hard_particle/calendar.hpp"

namespace bagnold::hard {

// First time tau >= 0 at which two spheres with separation r = x_i - x_j and relative velocity
// g = v_i - v_j reach contact distance sigma = a_i + a_j, or `never`.
//   |r + g tau|^2 = sigma^2  <=>  a tau^2 + 2 b tau + c = 0,  a = g.g, b = r.g, c = r.r - sigma^2.
// Only approaching pairs (b < 0) can collide. The earlier root (-b - sqrt(b^2 - a c)) / a loses all
// digits when a c << b^2; its equal c / (-b + sqrt(b^2 - a c)) (the product of the roots is c / a)
// is used instead, which is exact to round-off for every c. A pair at contact (c ~ 0, of either sign
// from round-off) that approaches collides now (tau = 0); one that separates (b >= 0) never does, so a
// pair that has just collided is not predicted to collide again.
inline double pair_collision_time(const auto& r, const auto& g, double sigma) {
  const double b = r.dot(g);
  if (b >= 0.0) return never;
  const double c = r.squaredNorm() - sigma * sigma;
  if (c <= 0.0) return 0.0; // overlapping by round-off and approaching: collide now
  // b^2 - a c = a (sigma^2 - |h|^2) with h = r - (b / a) g the separation at closest approach
  // (Lagrange's identity). Written this way the discriminant keeps its digits for distant, nearly
  // grazing pairs, where b^2 and a c agree to many digits and their difference would be noise.
  const double a = g.squaredNorm();
  const auto h = (r - (b / a) * g).eval();
  const double miss = sigma * sigma - h.squaredNorm();
  if (miss <= 0.0) return never; // passes by (or grazes)
  return c / (std::sqrt(a * miss) - b);
}

// pair_collision_time of several pairs at once (T = Lanes, see minimum_image.hpp), lane by lane bit for bit:
// p holds r and g per lane as MinimumImage::PairOf, whose rg(), rr(), gg() sum in the order of Eigen's
// dot and squaredNorm. Every lane's arithmetic is done; the cases are chosen afterwards, so no lane's
// branch stalls the other. Returns the times through `out` (one double per lane).
template <class P, class T>
void pair_collision_times(const P& p, T sigma, double* out) {
  constexpr int lanes = sizeof(T) / sizeof(double);
  constexpr int D = sizeof(p.r) / sizeof(T);
  const T b = p.rg();
  const T c = p.rr() - sigma * sigma;
  const T a = p.gg();
  const T q = b / a;
  T h[D];
  for (int k = 0; k < D; ++k) h[k] = p.r[k] - q * p.g[k];
  const T hh = D == 3 ? h[0] * h[0] + h[1] * h[1] + h[2] * h[2] : h[0] * h[0] + h[1] * h[1];
  const T miss = sigma * sigma - hh;
  const T am = a * miss;
  T root;
  for (int l = 0; l < lanes; ++l) root[l] = std::sqrt(am[l] > 0.0 ? am[l] : 0.0); // lanes without a root: unused
  const T t = c / (root - b);
  for (int l = 0; l < lanes; ++l) out[l] = !(b[l] < 0.0) ? never : c[l] <= 0.0 ? 0.0 : miss[l] <= 0.0 ? never : t[l];
}

// The same across the periodic, sheared box: r from Box::separation at the time both positions refer
// to, g with the velocity of the image that separation chose. The image moves rigidly (position
// +offset(t), velocity +gammadot L_y), so the prediction stays exact however long the flight.
template <int D>
double pair_collision_time(const Box<D>& box, const Vec<D>& xi, const Vec<D>& vi, const Vec<D>& xj, const Vec<D>& vj,
                           double sigma) {
  const PairSeparation<D> s = box.separation(xi, xj);
  return pair_collision_time(s.r, box.relative_velocity(vi, vj, s.image_y), sigma);
}

// First time tau >= 0 at which a point at offset d from the centre of a sphere of radius s, moving at v,
// reaches the sphere: |d + v tau| = s, the larger root of a tau^2 + 2 b tau + c = 0 (a = v.v,
// b = d.v, c = d.d - s^2 <= 0 inside). Written without cancellation for either sign of b; a point
// already outside by round-off leaves now. (The neighbour-list shell of each particle.)
inline double sphere_exit_time(const auto& d, const auto& v, double s) {
  const double a = v.squaredNorm();
  if (a == 0.0) return never;
  const double b = d.dot(v);
  const double c = d.squaredNorm() - s * s;
  if (c >= 0.0) return 0.0;
  const double root = std::sqrt(b * b - a * c);
  return b <= 0.0 ? (root - b) / a : -c / (b + root);
}

// Leaving an axis-aligned cell [lower, lower + width) in free flight.
struct CellExit {
  double time = never;
  int axis = 0;      // direction of the wall crossed
  int direction = 0; // +1 through the upper wall, -1 through the lower one (0 if never)
};

// Earliest wall crossing of a point at x moving at v inside the cell with lower corner `lower`.
// A point already past a wall it moves towards (round-off) leaves now (time 0), never before now.
template <int D>
CellExit cell_exit(const Vec<D>& x, const Vec<D>& v, const Vec<D>& lower, const Vec<D>& width) {
  CellExit exit;
  for (int k = 0; k < D; ++k) {
    double t = never;
    int dir = 0;
    if (v[k] > 0.0) {
      t = (lower[k] + width[k] - x[k]) / v[k];
      dir = 1;
    } else if (v[k] < 0.0) {
      t = (lower[k] - x[k]) / v[k];
      dir = -1;
    }
    if (t < exit.time) exit = {t < 0.0 ? 0.0 : t, k, dir};
  }
  return exit;
}

} // namespace bagnold::hard
