#pragma once
// CellGrid<D>: bins particles into cells at least `min_cell_size` wide and yields neighbour candidates,
// correctly across the Lees-Edwards boundary for any image offset.
//
// Guarantee: every pair whose minimum-image distance is below min_cell_size is yielded (exactly once by
// for_each_pair). In the top and bottom cell rows the stencil across y is shifted by the box's offset
// and widened to the cells the shifted range touches. Directions with fewer than three cells are
// searched whole, without visiting a cell twice, so small boxes work too.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "common/box.hpp"

namespace bagnold {

template <int D>
class CellGrid {
public:
  // Cell layout for this box and interaction range (> 0). The range must not exceed half of any
  // box length (minimum image would be ambiguous).
  CellGrid(const Box<D>& box, double min_cell_size);

  // A cell size for `particles` particles: min_cell_size, or wider in a dilute box so that there are at
  // most about `per_particle` cells a particle. Cells of the interaction range would be mostly empty
  // there, and their number grows as 1 / nu (soft engine, N = 300 at nu = 1e-7: 7 GB; at 1e-9 the
  // allocation failed); wider cells only add candidates that are far away.
  static double dilute_width(const Box<D>& box, double min_cell_size, std::size_t particles,
                             double per_particle = 8.0) {
    const double most = std::max(per_particle * static_cast<double>(particles), 1.0);
    return std::max(min_cell_size, std::pow(box.volume() / most, 1.0 / D));
  }

  // Bins the positions (which must be inside the box) and remembers the box's current offset.
  void build(const Box<D>& box, const std::vector<Vec<D>>& positions);

  // Calls f(j) for every particle j binned in a cell of the stencil around point x (j may be the
  // particle at x itself; callers skip it).
  template <class F>
  void for_each_candidate(const Vec<D>& x, F&& f) const;

  // Calls f(i, j) with i < j for every candidate pair, each pair once.
  template <class F>
  void for_each_pair(F&& f) const;

  [[nodiscard]] const std::array<int, D>& cells_per_side() const { return n_; }
  [[nodiscard]] const Vec<D>& cell_size() const { return width_; }
  [[nodiscard]] std::size_t cell_count() const { return start_.size() - 1; }
  [[nodiscard]] std::array<int, D> cell_coordinates(const Vec<D>& x) const;
  [[nodiscard]] std::size_t cell_index(const std::array<int, D>& c) const;
  // After build(): the cell of particle i, and the particles of a cell in increasing order.
  [[nodiscard]] std::uint32_t cell_of(std::size_t i) const { return cell_of_[i]; }
  [[nodiscard]] std::span<const std::uint32_t> members(std::size_t cell) const {
    return {sorted_.data() + start_[cell], sorted_.data() + start_[cell + 1]};
  }

  // Cells whose particles may lie within range of a point in cell c (sorted, no repeats).
  void stencil(const std::array<int, D>& c, std::vector<std::size_t>& out) const;

private:
  template <class F>
  void for_each_in_cell(std::size_t cell, F&& f) const {
    for (std::uint32_t k = start_[cell]; k < start_[cell + 1]; ++k) f(static_cast<std::size_t>(sorted_[k]));
  }

  Vec<D> lengths_;
  Vec<D> width_;
  std::array<int, D> n_{};
  double offset_ = 0.0;
  std::vector<std::uint32_t> start_;  // particles of cell c are sorted_[start_[c] .. start_[c+1])
  std::vector<std::uint32_t> sorted_; // particle indices ordered by cell
  std::vector<std::uint32_t> cell_of_;
  // Scratch of the const queries: a CellGrid is not to be shared between threads (none is; each list
  // build, packing and engine has its own).
  mutable std::vector<std::size_t> scratch_;
  mutable std::vector<std::size_t> candidate_cells_; // for_each_candidate's stencil (no allocation a call)
  // stencil()'s per-axis cell lists, kept so that a stencil per cell allocates nothing (a list build
  // asks for one per occupied cell).
  mutable std::vector<int> xs_, xs_plain_, zs_, xs_all_;
};

template <int D>
template <class F>
void CellGrid<D>::for_each_candidate(const Vec<D>& x, F&& f) const {
  stencil(cell_coordinates(x), candidate_cells_);
  for (std::size_t c : candidate_cells_) for_each_in_cell(c, f);
}

template <int D>
template <class F>
void CellGrid<D>::for_each_pair(F&& f) const {
  // Full stencil per cell, keeping i < j. The stencil relation is symmetric, so a pair in range is met
  // from both of its cells; the i < j test keeps exactly one of the two meetings.
  const std::size_t ncell = cell_count();
  std::array<int, D> c{};
  for (std::size_t cell = 0; cell < ncell; ++cell) {
    if (start_[cell] == start_[cell + 1]) continue;
    std::size_t rest = cell;
    for (int k = D - 1; k >= 0; --k) {
      c[k] = static_cast<int>(rest % static_cast<std::size_t>(n_[k]));
      rest /= static_cast<std::size_t>(n_[k]);
    }
    stencil(c, scratch_);
    for_each_in_cell(cell, [&](std::size_t i) {
      for (std::size_t other : scratch_)
        for_each_in_cell(other, [&](std::size_t j) {
          if (i < j) f(i, j);
        });
    });
  }
}

extern template class CellGrid<2>;
extern template class CellGrid<3>;

} // namespace bagnold
