#pragma once
// Verlet neighbour list with a skin, over the shared cell grid, Lees-Edwards aware.
//
// Between rebuilds particles are NOT wrapped back into the box: each listed pair keeps the image
// shift it was built with, so r_ij = x_i - x_j - shift_ij(t) needs no rounding in the force loop.
// For a pair seen through a y-image (image_y = +-1) the shift grows with the Lees-Edwards offset:
//   shift_ij(t) = base_shift_ij + image_y * shear_rate * L_y * (t - t_build) e_x.
// The peculiar velocity C = v - shear_rate y e_x is the same for an unwrapped particle and its
// wrapped image, so observables need no wrapping either.
//
// Rebuild rule: a pair not listed had |r| > cutoff + skin at the build. Since then each particle moved
// by its peculiar displacement (at most delta = max_peculiar_displacement), which changed r by at most
// 2 delta, and the shear changed r_x by strain times the pair's y-separation, which was at most
// cutoff + skin and has itself changed by at most 2 delta. So |r| cannot have fallen below the cutoff
// while
//   2 delta (1 + strain) + strain (cutoff + skin) < skin    (strain since the build).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "common/box.hpp"
#include "common/cell_grid.hpp"

namespace bagnold::soft {

// 32 bytes in 3D (the image in two bits beside j: 40 with an int of its own), the list being the
// largest stream the force loop reads. Particle indices below 2^30.
template <int D>
struct NeighbourPair {
  static constexpr std::uint32_t max_particles = 1u << 30;
  std::uint32_t i;
  std::uint32_t j : 30;
  std::uint32_t image_code : 2; // image_y + 1
  Vec<D> base_shift;            // x_j(image) - x_j at the build

  static NeighbourPair make(std::uint32_t i, std::uint32_t j, int image_y, const Vec<D>& base_shift) {
    return {i, j, static_cast<std::uint32_t>(image_y + 1), base_shift};
  }
  // Which y-image of j the pair uses (-1, 0, +1).
  [[nodiscard]] int image_y() const { return static_cast<int>(image_code) - 1; }
  void set_image_y(int image_y) { image_code = static_cast<std::uint32_t>(image_y + 1); }
};

// The largest contact distance a_i + a_j of a set of radii: twice the largest (a list's cutoff).
inline double largest_contact_distance(const std::vector<double>& radius) {
  double a = 0.0;
  for (double r : radius) a = std::max(a, r);
  return 2.0 * a;
}

template <int D>
class NeighbourList {
public:
  // cutoff: the largest contact distance a_i + a_j; skin > 0.
  NeighbourList(double cutoff, double skin);

  // Wraps every particle into the box (shifting velocities across y), bins them and lists every pair
  // closer than cutoff + skin. `time` is the simulation time of the build.
  void build(Box<D>& box, std::vector<Vec<D>>& positions, std::vector<Vec<D>>& velocities, double time);

  // The peculiar displacement of each particle since the build and the largest squared one, which the
  // engine's drift loop accumulates every step.
  [[nodiscard]] Vec<D>* displacement_data() { return displacement_.data(); }
  [[nodiscard]] double max_displacement2() const { return max_displacement2_; }
  void set_max_displacement2(double d2) { max_displacement2_ = d2; }
  [[nodiscard]] bool needs_rebuild(double shear_rate, double time) const;

  [[nodiscard]] const std::vector<NeighbourPair<D>>& pairs() const { return pairs_; }
  // Extra x-shift of image_y = +1 pairs since the build: shear_rate * L_y * (t - t_build).
  [[nodiscard]] double offset_growth(double image_velocity, double time) const {
    return image_velocity * (time - build_time_);
  }
  [[nodiscard]] double build_time() const { return build_time_; }
  [[nodiscard]] double cutoff() const { return cutoff_; }
  [[nodiscard]] double skin() const { return skin_; }
  [[nodiscard]] std::size_t builds() const { return builds_; }

  // For checkpoints: the complete list state.
  struct State {
    std::vector<NeighbourPair<D>> pairs;
    std::vector<Vec<D>> displacement;
    double max_displacement2;
    double build_time;
    std::size_t builds;
  };
  [[nodiscard]] State state() const { return {pairs_, displacement_, max_displacement2_, build_time_, builds_}; }
  void set_state(State s);

private:
  double cutoff_;
  double skin_;
  std::vector<NeighbourPair<D>> pairs_; // sorted by (i, j), i < j
  std::vector<Vec<D>> displacement_;
  double max_displacement2_ = 0.0;
  double build_time_ = 0.0;
  std::size_t builds_ = 0;
  // Scratch of build(), kept to avoid reallocating at every build.
  std::vector<std::size_t> stencil_;
};

extern template class NeighbourList<2>;
extern template class NeighbourList<3>;

} // namespace bagnold::soft
