#pragma once
// Verlet neighbour list with a skin, over the shared cell grid, Lees-Edwards aware.
//
// Between rebuilds particles are NOT wrapped back into the box: each listed pair keeps the periodic
// image it was built with, so r_ij = x_i - x_j - shift_ij(t) needs no rounding in the force loop.
// The shift of image n = (n_x, n_y, n_z) is the same for every pair using it (the list keeps a table
// of them); for a y-image (n_y = +-1) it grows with the Lees-Edwards offset:
//   shift_n(t) = (n_x L_x + n_y offset_build, n_y L_y, n_z L_z) + n_y * shear_rate * L_y * (t - t_build) e_x.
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

// Which periodic image of j a listed pair uses: the image n = (n_x, n_y[, n_z]) boxes away, with
// n_y, n_z in {-1, 0, 1} and n_x in {-2, ..., 2} (under Lees-Edwards the y-images are displaced by the
// offset, in [0, L_x), which can take the nearest x-image one box further). One small number, so that
// a listed pair needs no shift of its own: the list's image table holds each image's shift.
template <int D>
struct ImageCode {
  static constexpr std::uint32_t count = D == 2 ? 15 : 45;
  static constexpr std::uint32_t encode(int nx, int ny, int nz = 0) {
    const auto x = static_cast<std::uint32_t>(nx + 2), y = static_cast<std::uint32_t>(ny + 1);
    if constexpr (D == 2) return x * 3 + y;
    else return (x * 3 + y) * 3 + static_cast<std::uint32_t>(nz + 1);
  }
  static constexpr int image_x(std::uint32_t code) { return static_cast<int>(code / (D == 2 ? 3 : 9)) - 2; }
  static constexpr int image_y(std::uint32_t code) { return static_cast<int>((D == 2 ? code : code / 3) % 3) - 1; }
  static constexpr int image_z(std::uint32_t code) { return D == 2 ? 0 : static_cast<int>(code % 3) - 1; }
  // The image -n (the pair seen from j): every digit d of the code becomes its largest value minus d.
  static constexpr std::uint32_t opposite(std::uint32_t code) { return count - 1 - code; }
};

// 8 bytes: the list is the largest stream the force loop reads (it was 32 with a shift of its own per
// pair: 4.3 pairs a particle at nu = 0.55 made it five times the positions). Particle indices below 2^26.
// j and the image share a word by hand, not as bit-fields: GCC vectorises no loop that reads a
// bit-field. (A screen vectorised with gathers was tried: 0.93 at N = 2000, the gathers being slow.)
template <int D>
struct NeighbourPair {
  static constexpr int j_bits = 26;
  static constexpr std::uint32_t max_particles = 1u << j_bits;
  std::uint32_t i;
  std::uint32_t j_image; // j in the low 26 bits, the ImageCode above them

  static NeighbourPair make(std::uint32_t i, std::uint32_t j, std::uint32_t image) {
    return {i, j | (image << j_bits)};
  }
  [[nodiscard]] std::uint32_t j() const { return j_image & (max_particles - 1); }
  [[nodiscard]] std::uint32_t image() const { return j_image >> j_bits; }
  // Which y-image of j the pair uses (-1, 0, +1).
  [[nodiscard]] int image_y() const { return ImageCode<D>::image_y(image()); }
};
static_assert(ImageCode<3>::count <= 64 && sizeof(NeighbourPair<3>) == 8);

// What the force loop needs of an image at one instant, four numbers from image_terms + 4 * code: the
// shift of j's image x_j(image) - x_j (its x part grown with the Lees-Edwards offset since the build;
// the third number 0 in 2D) and the image's extra velocity in x. A flat array of doubles, not
// structures, so that a vectorised loop can gather from it.
constexpr std::size_t image_terms_stride = 4;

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
  // The shift x_j(image) - x_j of an image at the build: (n_x L_x + n_y offset, n_y L_y, n_z L_z) with
  // the box's offset at the build.
  [[nodiscard]] Vec<D> image_shift(std::uint32_t code) const;
  // Every image's terms at `time` (image_terms_stride * ImageCode<D>::count numbers): the shift's x part
  // grows by n_y * image_velocity * (time - t_build), the image moves faster by n_y * image_velocity.
  void image_terms(double image_velocity, double time, double* out) const;
  [[nodiscard]] double build_offset() const { return build_offset_; }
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
    Vec<D> box_lengths; // the box and its offset at the build, which make the image shifts
    double build_offset;
  };
  [[nodiscard]] State state() const {
    return {pairs_, displacement_, max_displacement2_, build_time_, builds_, box_lengths_, build_offset_};
  }
  void set_state(State s);

private:
  double cutoff_;
  double skin_;
  std::vector<NeighbourPair<D>> pairs_; // sorted by (i, j), i < j
  std::vector<Vec<D>> displacement_;
  double max_displacement2_ = 0.0;
  double build_time_ = 0.0;
  std::size_t builds_ = 0;
  Vec<D> box_lengths_ = Vec<D>::Zero();
  double build_offset_ = 0.0;
  // Scratch of build(), kept to avoid reallocating at every build.
  std::vector<std::size_t> stencil_;
};

extern template class NeighbourList<2>;
extern template class NeighbourList<3>;

} // namespace bagnold::soft
