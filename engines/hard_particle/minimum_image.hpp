#pragma once
// MinimumImage<D>: Box::separation and Box::relative_velocity for the engine's inner loop, inline and
// without libm rounding calls (std::round is a call on baseline x86-64 and was a quarter of the run
// time). Same convention and result as Box (tested against it): r = x_i - x_j(image), image_y = +1
// when j's image one box above is the nearer. It assumes what the cell stencil guarantees: positions
// at most a fraction of a box outside the box, so that each direction needs one rounding only.
#include "common/box.hpp"

namespace bagnold::hard {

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
  static double nearest(double x) {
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

private:
  Vec<D> lengths_, inverse_;
  double offset_ = 0.0, image_velocity_ = 0.0;
};

} // namespace bagnold::hard
