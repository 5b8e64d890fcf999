#include "common/cell_grid.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "common/errors.hpp"

namespace bagnold {

template <int D>
CellGrid<D>::CellGrid(const Box<D>& box, double min_cell_size) : lengths_(box.lengths()) {
  require_in_range("cell_grid.min_cell_size", min_cell_size, Range::positive());
  for (int k = 0; k < D; ++k) {
    if (min_cell_size > 0.5 * lengths_[k])
      throw InputError(fmt::format("the interaction range {} exceeds half the box length {} in direction {}: "
                                   "use more particles or a larger box",
                                   min_cell_size, lengths_[k], "xyz"[k]));
    n_[k] = std::max(1, static_cast<int>(std::floor(lengths_[k] / min_cell_size)));
    width_[k] = lengths_[k] / n_[k];
  }
  std::size_t total = 1;
  for (int k = 0; k < D; ++k) total *= static_cast<std::size_t>(n_[k]);
  start_.assign(total + 1, 0);
}

template <int D>
std::array<int, D> CellGrid<D>::cell_coordinates(const Vec<D>& x) const {
  std::array<int, D> c{};
  for (int k = 0; k < D; ++k) {
    // Clamped as a double: round-off at the box edges, and a position gone non-finite (a blown-up
    // state) gets a cell rather than an int overflow (NaN: cell 0).
    const double ck = std::floor((x[k] + 0.5 * lengths_[k]) / width_[k]);
    c[k] = ck >= 0.0 ? static_cast<int>(std::min(ck, static_cast<double>(n_[k] - 1))) : 0;
  }
  return c;
}

template <int D>
std::size_t CellGrid<D>::cell_index(const std::array<int, D>& c) const {
  std::size_t index = 0;
  for (int k = 0; k < D; ++k) index = index * static_cast<std::size_t>(n_[k]) + static_cast<std::size_t>(c[k]);
  return index;
}

template <int D>
void CellGrid<D>::build(const Box<D>& box, const std::vector<Vec<D>>& positions) {
  assert((box.lengths() - lengths_).norm() == 0.0);
  offset_ = box.offset();
  const std::size_t ncell = cell_count();
  cell_of_.resize(positions.size());
  std::fill(start_.begin(), start_.end(), 0u);
  for (std::size_t i = 0; i < positions.size(); ++i) {
    // Inside, or no longer a position at all (a state an unstable soft step blew up, which the run
    // reports; such positions are binned into a cell like any other, not read out of bounds).
    assert(box.contains(positions[i]) || !positions[i].allFinite());
    cell_of_[i] = static_cast<std::uint32_t>(cell_index(cell_coordinates(positions[i])));
    ++start_[cell_of_[i] + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) start_[c + 1] += start_[c];
  sorted_.resize(positions.size());
  std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
  for (std::size_t i = 0; i < positions.size(); ++i) sorted_[fill[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
}

namespace {
int mod(int a, int n) { return ((a % n) + n) % n; }

// Cell indices along one direction: the three around c, or all of them when there are fewer than 3.
void neighbours_1d(int c, int n, std::vector<int>& out) {
  out.clear();
  if (n < 3) {
    for (int k = 0; k < n; ++k) out.push_back(k);
  } else {
    for (int d = -1; d <= 1; ++d) out.push_back(mod(c + d, n));
  }
}

// x-cells that may hold a partner of a point in x-cell c when the partner is seen through a y-image
// shifted by `shift` (in cell widths): partners at x_j + shift*w must lie within one width of cell c.
void shifted_neighbours_x(int c, int n, double shift, std::vector<int>& out) {
  out.clear();
  if (n < 3) {
    for (int k = 0; k < n; ++k) out.push_back(k);
    return;
  }
  const int first = static_cast<int>(std::floor(c - 1 - shift));
  const int last = static_cast<int>(std::floor(c + 2 - shift));
  for (int k = first; k <= last; ++k) out.push_back(mod(k, n));
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}
} // namespace

template <int D>
void CellGrid<D>::stencil(const std::array<int, D>& c, std::vector<std::size_t>& out) const {
  out.clear();
  std::vector<int>& xs = xs_;
  std::vector<int>& xs_plain = xs_plain_;
  std::vector<int>& zs = zs_;
  zs.assign(1, 0);
  neighbours_1d(c[0], n_[0], xs_plain);
  if constexpr (D == 3) neighbours_1d(c[2], n_[2], zs);

  const int ny = n_[1];
  const bool sheared_images = offset_ != 0.0;
  const double shift = offset_ / width_[0];
  auto emit_row = [&](int row, const std::vector<int>& x_cells) {
    for (int cx : x_cells)
      for (int cz : zs) {
        std::array<int, D> cell{};
        cell[0] = cx;
        cell[1] = row;
        if constexpr (D == 3) cell[2] = cz;
        out.push_back(cell_index(cell));
      }
  };

  if (ny < 3) {
    // Every row is a neighbour row and a pair may meet through any y-image: search x whole when the
    // images are shifted.
    std::vector<int>& xs_all = xs_all_;
    xs_all = xs_plain;
    if (sheared_images) {
      xs_all.clear();
      for (int k = 0; k < n_[0]; ++k) xs_all.push_back(k);
    }
    for (int row = 0; row < ny; ++row) emit_row(row, xs_all);
  } else {
    for (int dy = -1; dy <= 1; ++dy) {
      const int raw = c[1] + dy;
      if (raw >= ny) { // partner row seen as the image above, displaced by +offset
        shifted_neighbours_x(c[0], n_[0], shift, xs);
        emit_row(0, xs);
      } else if (raw < 0) { // partner row seen as the image below, displaced by -offset
        shifted_neighbours_x(c[0], n_[0], -shift, xs);
        emit_row(ny - 1, xs);
      } else {
        emit_row(raw, xs_plain);
      }
    }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}

template class CellGrid<2>;
template class CellGrid<3>;

} // namespace bagnold
