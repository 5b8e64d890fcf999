#pragma once
// MinimumImage<D>: Box::separation and Box::relative_velocity for the engine's inner loop, inline and
// without libm rounding calls (std::round is a call on baseline x86-64 and was a quarter of the run
// time). Same convention and result as Box (tested against it): r = x_i - x_j(image), image_y = +1
// when j's image one box above is the nearer. It assumes what the cell stencil guarantees: positions
// at most a fraction of a box outside the box, so that each direction needs one rounding only.
#include "common/box.hpp"

namespace bagnold::hard {

// Two doubles in one vector register (the GCC/Clang vector extension; SSE2 on x86-64): lane-wise IEEE
// arithmetic, the same operations in the same order as on one double, so each lane's result is bit for
// bit the scalar one. The candidate screen works on two candidates at once with it.
using Lanes = double __attribute__((vector_size(16)));

template <int D>
class MinimumImage {
public:
  explicit MinimumImage(const Box<D>& box) : lengths_(box.lengths()), inverse_(lengths_.cwiseInverse()) { set(box); }

  // The offset changes with time: refresh from the box at every event.
  void set(const Box<D>& box) {
    offset_ = box.offset();
    image_velocity_ = box.image_velocity();
  }

  // Nearest integer to x for |x| < 2^51, without a branch: adding 1.5 * 2^52 leaves no fraction bits, so
  // the sum is rounded to an integer (ties to even; at a tie either image is as near).
  template <class T>
  static T nearest(T x) {
    constexpr double shifter = 0x1.8p52;
    return (x + shifter) - shifter; // IEEE arithmetic: not folded to x without -ffast-math
  }

  // r = x_i - x_j over the nearest image; returns image_y.
  int separation(const Vec<D>& xi, const Vec<D>& xj, Vec<D>& r) const {
    r = xi - xj;
    const double image_y = nearest(r.y() * inverse_.y());
    r.y() -= image_y * lengths_.y();
    r.x() -= image_y * offset_;
    r.x() -= lengths_.x() * nearest(r.x() * inverse_.x());
    if constexpr (D == 3) r.z() -= lengths_.z() * nearest(r.z() * inverse_.z());
    return static_cast<int>(image_y);
  }

  // g = v_i - v_j(image) for the image chosen by separation().
  void relative_velocity(const Vec<D>& vi, const Vec<D>& vj, int image_y, Vec<D>& g) const {
    g = vi - vj;
    g.x() -= image_y * image_velocity_;
  }

  // Separation and relative velocity of a pair as plain numbers, j's position taken dt after its stored
  // one: the same arithmetic as separation() and relative_velocity() (each component in the same order,
  // so bit for bit the same), for the engine's candidate loop. There the Eigen vectors, written one
  // component at a time through references, were kept on the stack, and reading them back whole
  // stalled store forwarding on every candidate (a sixth of the search time).
  // T is double, or Lanes (two candidates at once, each lane with exactly the numbers it gets alone).
  template <class T>
  struct PairOf {
    T r[D];
    T g[D];
    [[nodiscard]] T rg() const { return D == 3 ? r[0] * g[0] + r[1] * g[1] + r[2] * g[2] : r[0] * g[0] + r[1] * g[1]; }
    [[nodiscard]] T rr() const { return D == 3 ? r[0] * r[0] + r[1] * r[1] + r[2] * r[2] : r[0] * r[0] + r[1] * r[1]; }
    [[nodiscard]] T gg() const { return D == 3 ? g[0] * g[0] + g[1] * g[1] + g[2] * g[2] : g[0] * g[0] + g[1] * g[1]; }
  };
  using Pair = PairOf<double>;
  template <class T>
  [[nodiscard]] PairOf<T> pair(const Vec<D>& xi, const Vec<D>& vi, const T* xj, const T* vj, T dt) const {
    PairOf<T> p;
    for (int a = 0; a < D; ++a) {
      p.r[a] = xi[a] - (xj[a] + vj[a] * dt);
      p.g[a] = vi[a] - vj[a];
    }
    const T image_y = nearest(p.r[1] * inverse_.y());
    p.r[1] -= image_y * lengths_.y();
    p.r[0] -= image_y * offset_;
    p.r[0] -= lengths_.x() * nearest(p.r[0] * inverse_.x());
    if constexpr (D == 3) p.r[2] -= lengths_.z() * nearest(p.r[2] * inverse_.z());
    // image_y is a whole number (never -0: the shifter's sum rounds to +0), so this is relative_velocity's
    // int times the image velocity exactly.
    p.g[0] -= image_y * image_velocity_;
    return p;
  }
  [[nodiscard]] Pair pair(const Vec<D>& xi, const Vec<D>& vi, const Vec<D>& xj, const Vec<D>& vj, double dt) const {
    return pair<double>(xi, vi, xj.data(), vj.data(), dt);
  }

  // |separation(xi, xj)|^2 with the same arithmetic, as plain numbers (see Pair); T as there.
  template <class T>
  [[nodiscard]] T squared_distance(const Vec<D>& xi, const T* xj) const {
    T r[D];
    for (int a = 0; a < D; ++a) r[a] = xi[a] - xj[a];
    const T image_y = nearest(r[1] * inverse_.y());
    r[1] -= image_y * lengths_.y();
    r[0] -= image_y * offset_;
    r[0] -= lengths_.x() * nearest(r[0] * inverse_.x());
    if constexpr (D == 3) {
      r[2] -= lengths_.z() * nearest(r[2] * inverse_.z());
      return r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
    } else {
      return r[0] * r[0] + r[1] * r[1];
    }
  }
  [[nodiscard]] double squared_distance(const Vec<D>& xi, const Vec<D>& xj) const {
    return squared_distance<double>(xi, xj.data());
  }

private:
  Vec<D> lengths_, inverse_;
  double offset_ = 0.0, image_velocity_ = 0.0;
};

} // namespace bagnold::hard
