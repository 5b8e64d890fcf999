#include "common/box.hpp"

#include <cmath>

#include "common/errors.hpp"

namespace bagnold {

namespace {
// The number of whole boxes k such that x - k L lies in [-L/2, L/2), and that remainder. Round-off
// near the edges is settled by stepping one box at a time and re-checking, so the remainder is
// always inside and always equals x - k L as computed (k and the remainder never disagree).
struct Folded {
  double x;
  int boxes;
};
Folded fold(double x, double L) {
  // A position more than 2^30 boxes away, or not a number, belongs to a state that blew up (an unstable
  // soft step): it becomes NaN, which the run reports, instead of overflowing the int (undefined).
  const double boxes = std::floor(x / L + 0.5);
  if (!(std::abs(boxes) < 1073741824.0)) return {NAN, 0};
  int k = static_cast<int>(boxes);
  double r = x - k * L;
  for (int guard = 0; guard < 4; ++guard) {
    if (r >= 0.5 * L) {
      ++k;
      r = x - k * L;
    } else if (r < -0.5 * L) {
      --k;
      r = x - k * L;
    } else {
      break;
    }
  }
  return {r, k};
}
} // namespace

template <int D>
Box<D>::Box(const Vec<D>& lengths, double shear_rate, double offset) : lengths_(lengths), shear_rate_(shear_rate) {
  static const char* names[] = {"box.Lx", "box.Ly", "box.Lz"};
  for (int k = 0; k < D; ++k) require_in_range(names[k], lengths_[k], Range::positive());
  if (!std::isfinite(shear_rate_)) require_in_range("flow.shear_rate", shear_rate_, Range{-INFINITY, INFINITY});
  set_offset(offset);
}

template <int D>
void Box<D>::set_offset(double offset) {
  require_in_range("box.offset", offset, Range{-INFINITY, INFINITY, true, true});
  const double Lx = lengths_.x();
  offset_ = offset - Lx * std::floor(offset / Lx);
  if (offset_ >= Lx) offset_ -= Lx;
}

template <int D>
void Box<D>::advance_offset(double dt) {
  if (shear_rate_ != 0.0) set_offset(offset_ + image_velocity() * dt);
}

template <int D>
int Box<D>::wrap(Vec<D>& x, Vec<D>& v) const {
  const Folded y = fold(x.y(), lengths_.y());
  const int crossed = y.boxes;
  x.y() = y.x; // itself when no box was crossed (x - 0 L); NaN for a blown-up state
  if (crossed != 0) {
    // Leaving through the top (crossed > 0) re-enters at the bottom as the image one box below,
    // which lags by the offset and moves slower by the image velocity.
    x.x() -= crossed * offset_;
    v.x() -= crossed * image_velocity();
  }
  x.x() = fold(x.x(), lengths_.x()).x;
  if constexpr (D == 3) x.z() = fold(x.z(), lengths_.z()).x;
  return crossed;
}

template <int D>
void Box<D>::wrap_position(Vec<D>& x) const {
  Vec<D> v = Vec<D>::Zero();
  wrap(x, v);
}

template <int D>
bool Box<D>::contains(const Vec<D>& x) const {
  for (int k = 0; k < D; ++k)
    if (!(x[k] >= -0.5 * lengths_[k] && x[k] < 0.5 * lengths_[k])) return false;
  return true;
}

template <int D>
PairSeparation<D> Box<D>::separation(const Vec<D>& xi, const Vec<D>& xj) const {
  Vec<D> r = xi - xj;
  // Choose the y-image first: the image of j one box above sits at (x_j + offset, y_j + L_y).
  const int image_y = static_cast<int>(std::round(r.y() / lengths_.y()));
  r.y() -= image_y * lengths_.y();
  r.x() -= image_y * offset_;
  r.x() -= lengths_.x() * std::round(r.x() / lengths_.x());
  if constexpr (D == 3) r.z() -= lengths_.z() * std::round(r.z() / lengths_.z());
  return {r, image_y};
}

template <int D>
Vec<D> Box<D>::relative_velocity(const Vec<D>& vi, const Vec<D>& vj, int image_y) const {
  Vec<D> g = vi - vj;
  g.x() -= image_y * image_velocity(); // the image of j above moves faster by shear_rate * L_y
  return g;
}

template <int D>
Vec<D> Box<D>::streaming_velocity(const Vec<D>& x) const {
  Vec<D> u = Vec<D>::Zero();
  u.x() = shear_rate_ * x.y();
  return u;
}

template <int D>
Vec<D> Box<D>::peculiar_velocity(const Vec<D>& x, const Vec<D>& v) const {
  return v - streaming_velocity(x);
}

template class Box<2>;
template class Box<3>;

} // namespace bagnold
