#pragma once
// Box<D>: periodic box centred on the origin, with Lees-Edwards simple shear in x along y.
//
// Positions live in [-L/2, L/2) in every direction. The streaming velocity is u = shear_rate * y e_x,
// so the mean flow is zero in the box and the image one box above (y + L_y) is displaced by +offset in
// x and moves at +shear_rate * L_y. The offset (shear_rate * L_y * t mod L_x) is state: it is saved and
// restored with the box. Lees-Edwards lives here, once; both engines use this class.
#include <cmath>

#include "common/geometry.hpp"

namespace bagnold {

// A pair separation under minimum image: r = x_i - x_j(image) and which y-image of j was used
// (image_y = +1: j's image one box above i was nearer, so r was reduced by one L_y).
template <int D>
struct PairSeparation {
  Vec<D> r;
  int image_y;
};

template <int D>
class Box {
public:
  // lengths > 0 in every direction; shear_rate may be 0 (plain periodic box).
  explicit Box(const Vec<D>& lengths, double shear_rate = 0.0, double offset = 0.0);

  [[nodiscard]] const Vec<D>& lengths() const { return lengths_; }
  [[nodiscard]] double length(int k) const { return lengths_[k]; }
  [[nodiscard]] double volume() const { return lengths_.prod(); }
  [[nodiscard]] double shear_rate() const { return shear_rate_; }
  // Velocity jump between adjacent y-images: shear_rate * L_y.
  [[nodiscard]] double image_velocity() const { return shear_rate_ * lengths_.y(); }

  // Lees-Edwards image offset in [0, L_x).
  [[nodiscard]] double offset() const { return offset_; }
  void set_offset(double offset);
  // Moves the images forward by time dt: offset += shear_rate * L_y * dt (mod L_x).
  void advance_offset(double dt);

  // Maps a particle back into the box. Crossing y shifts x by the offset and v_x by the image velocity,
  // so that position and velocity stay the same physical image. Returns the number of y-boxes crossed
  // (positive if the particle left through the top).
  int wrap(Vec<D>& x, Vec<D>& v) const;
  // Position-only wrap for points that carry no velocity (e.g. cell-grid queries).
  void wrap_position(Vec<D>& x) const;
  [[nodiscard]] bool contains(const Vec<D>& x) const;

  // Minimum-image separation r_ij = x_i - x_j across the sheared boundary. Exact when the true
  // separation is shorter than half the box in every direction.
  [[nodiscard]] PairSeparation<D> separation(const Vec<D>& xi, const Vec<D>& xj) const;
  // g_ij = v_i - v_j(image) for the image selected by separation(): the image of j at
  // y_j + image_y L_y moves at v_j + image_y * shear_rate * L_y e_x.
  [[nodiscard]] Vec<D> relative_velocity(const Vec<D>& vi, const Vec<D>& vj, int image_y) const;

  // Streaming velocity at a (wrapped) position and the peculiar velocity C = v - shear_rate * y e_x.
  [[nodiscard]] Vec<D> streaming_velocity(const Vec<D>& x) const;
  [[nodiscard]] Vec<D> peculiar_velocity(const Vec<D>& x, const Vec<D>& v) const;

private:
  Vec<D> lengths_;
  double shear_rate_;
  double offset_ = 0.0;
};

extern template class Box<2>;
extern template class Box<3>;

} // namespace bagnold
