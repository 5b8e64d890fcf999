#include "engines/soft_particle/neighbour_list.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "common/errors.hpp"

namespace bagnold::soft {

template <int D>
NeighbourList<D>::NeighbourList(double cutoff, double skin) : cutoff_(cutoff), skin_(skin) {
  require_in_range("contact cutoff", cutoff, Range::positive());
  require_in_range("engine.skin", skin, Range::positive());
}

template <int D>
void NeighbourList<D>::build(Box<D>& box, std::vector<Vec<D>>& positions, std::vector<Vec<D>>& velocities,
                             double time) {
  for (std::size_t i = 0; i < positions.size(); ++i) box.wrap(positions[i], velocities[i]);
  const double range = cutoff_ + skin_;
  CellGrid<D> grid(box, CellGrid<D>::dilute_width(box, range, positions.size()));
  // The particles binned by cell, each cell's in increasing order, and the box's offset for the stencils.
  grid.build(box, positions);
  const std::size_t n = positions.size();
  const std::size_t cells = grid.cell_count();
  pairs_.clear();
  const double range2 = range * range;
  box_lengths_ = box.lengths();
  build_offset_ = box.offset();
  // Pairs well inside the box (|x_i - x_j| < 0.49 L in every direction) are their own minimum image
  // (image 0, no shift), and skip the roundings of choosing one.
  Vec<D> inside;
  for (int a = 0; a < D; ++a) inside[a] = 0.49 * box.length(a);
  constexpr std::uint32_t direct_image = ImageCode<D>::encode(0, 0, 0);
  const auto consider = [&](std::size_t i, std::size_t j) {
    const double* xi = positions[i].data();
    const double* xj = positions[j].data();
    bool direct = true;
    double r2 = 0.0;
    Vec<D> r;
    for (int a = 0; a < D; ++a) {
      r[a] = xi[a] - xj[a];
      direct = direct && std::abs(r[a]) < inside[a];
      r2 += r[a] * r[a];
    }
    std::uint32_t image = direct_image;
    if (!direct) {
      // The nearest image as Box::separation chooses it (y first: the y-images are displaced by the
      // offset), and the separation through it as the force loop will compute it.
      const int ny = static_cast<int>(std::round(r.y() / box_lengths_.y()));
      const int nx = static_cast<int>(std::round((r.x() - ny * build_offset_) / box_lengths_.x()));
      const int nz = D == 3 ? static_cast<int>(std::round(r[D - 1] / box_lengths_[D - 1])) : 0;
      image = ImageCode<D>::encode(nx, ny, nz);
      r -= image_shift(image);
      r2 = r.squaredNorm();
    }
    if (r2 >= range2) return;
    pairs_.push_back(NeighbourPair<D>::make(static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j), image));
  };
  // Particle by particle, in index order, each with the partners of larger index in the stencil of its
  // cell (the pairs CellGrid::for_each_pair yields, each once): the rows come out in order of i and
  // only each short row needs sorting by j. Sorting the whole list was a large part of a rebuild, and
  // walking the particles in memory order reads their positions in order.
  std::size_t stencil_cell = cells; // the cell stencil_ is for (none yet)
  for (std::size_t i = 0; i < n; ++i) {
    if (grid.cell_of(i) != stencil_cell) {
      stencil_cell = grid.cell_of(i);
      std::array<int, D> c{};
      std::size_t rest = stencil_cell;
      for (int k = D - 1; k >= 0; --k) {
        c[k] = static_cast<int>(rest % static_cast<std::size_t>(grid.cells_per_side()[k]));
        rest /= static_cast<std::size_t>(grid.cells_per_side()[k]);
      }
      grid.stencil(c, stencil_);
    }
    const std::size_t row = pairs_.size();
    for (std::size_t cell : stencil_)
      for (const std::uint32_t j : grid.members(cell))
        if (i < j) consider(i, j);
    // Insertion sort: a row holds a few pairs (4 on average at nu = 0.55).
    for (std::size_t a = row + 1; a < pairs_.size(); ++a) {
      const NeighbourPair<D> moving = pairs_[a];
      std::size_t b = a;
      for (; b > row && pairs_[b - 1].j() > moving.j(); --b) pairs_[b] = pairs_[b - 1];
      pairs_[b] = moving;
    }
  }
  displacement_.assign(positions.size(), Vec<D>::Zero());
  max_displacement2_ = 0.0;
  build_time_ = time;
  ++builds_;
}

template <int D>
Vec<D> NeighbourList<D>::image_shift(std::uint32_t code) const {
  const int ny = ImageCode<D>::image_y(code);
  Vec<D> shift;
  shift.x() = ImageCode<D>::image_x(code) * box_lengths_.x() + ny * build_offset_;
  shift.y() = ny * box_lengths_.y();
  if constexpr (D == 3) shift.z() = ImageCode<D>::image_z(code) * box_lengths_.z();
  return shift;
}

template <int D>
void NeighbourList<D>::image_terms(double image_velocity, double time, double* out) const {
  const double growth = image_velocity * (time - build_time_);
  for (std::uint32_t code = 0; code < ImageCode<D>::count; ++code) {
    const Vec<D> shift = image_shift(code);
    const int ny = ImageCode<D>::image_y(code);
    double* terms = out + image_terms_stride * code;
    terms[0] = shift.x() + ny * growth;
    terms[1] = shift.y();
    terms[2] = D == 3 ? shift[D - 1] : 0.0;
    terms[3] = ny * image_velocity;
  }
}

template <int D>
bool NeighbourList<D>::needs_rebuild(double shear_rate, double time) const {
  const double strain = std::abs(shear_rate) * (time - build_time_);
  const double moved = std::sqrt(max_displacement2_);
  return 2.0 * moved * (1.0 + strain) + strain * (cutoff_ + skin_) >= skin_;
}

template <int D>
void NeighbourList<D>::set_state(State s) {
  pairs_ = std::move(s.pairs);
  displacement_ = std::move(s.displacement);
  max_displacement2_ = s.max_displacement2;
  build_time_ = s.build_time;
  builds_ = s.builds;
  box_lengths_ = s.box_lengths;
  build_offset_ = s.build_offset;
}

template class NeighbourList<2>;
template class NeighbourList<3>;

} // namespace bagnold::soft
