#include "engines/soft_particle/neighbour_list.hpp"

#include <algorithm>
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
  CellGrid<D> grid(box, range);
  grid.build(box, positions);
  pairs_.clear();
  const double range2 = range * range;
  // Pairs well inside the box (|x_i - x_j| < 0.49 L in every direction) are their own minimum image:
  // separation() would return x_i - x_j itself, with no shift. Those (most) skip its divisions and
  // roundings; the list is the same, bit for bit.
  Vec<D> inside;
  for (int a = 0; a < D; ++a) inside[a] = 0.49 * box.length(a);
  grid.for_each_pair([&](std::size_t i, std::size_t j) {
    const double* xi = positions[i].data();
    const double* xj = positions[j].data();
    bool direct = true;
    double r2 = 0.0;
    for (int a = 0; a < D; ++a) {
      const double ra = xi[a] - xj[a];
      direct = direct && std::abs(ra) < inside[a];
      r2 += ra * ra;
    }
    if (direct) {
      if (r2 >= range2) return;
      pairs_.push_back({static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j), 0, Vec<D>::Zero()});
      return;
    }
    const auto sep = box.separation(positions[i], positions[j]);
    if (sep.r.squaredNorm() >= range2) return;
    // r = x_i - x_j - base_shift: the shift is what separation() subtracted beyond x_i - x_j.
    const Vec<D> base_shift = positions[i] - positions[j] - sep.r;
    pairs_.push_back({static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j), sep.image_y, base_shift});
  });
  std::sort(pairs_.begin(), pairs_.end(),
            [](const auto& a, const auto& b) { return a.i != b.i ? a.i < b.i : a.j < b.j; });
  displacement_.assign(positions.size(), Vec<D>::Zero());
  max_displacement2_ = 0.0;
  build_time_ = time;
  ++builds_;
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
}

template class NeighbourList<2>;
template class NeighbourList<3>;

} // namespace bagnold::soft
