#include "engines/hard_particle/cell_lattice.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "common/errors.hpp"

namespace bagnold::hard {

namespace {
int mod(int a, int n) { return ((a % n) + n) % n; }

template <int D>
bool displaced(const Box<D>& box) {
  return box.shear_rate() != 0.0 || box.offset() != 0.0;
}

// Cells the engine needs along an axis: 4 (a 3-cell stencil that never sees a cell twice), 5 along x
// under shear (the sheared stencil's 4 columns and one to spare).
int cells_needed(int axis, bool sheared) { return (axis == 0 && sheared) ? 5 : 4; }

// The cell width: at least min_cell_size, and wide enough that there are at most about 8 cells a
// particle (at least 1024 cells; a cell holds some 180 bytes): in a dilute box cells of the contact size
// would be mostly empty and their memory unbounded (N = 500 at nu = 1e-5: 2.6e7 cells, 1.3 GB), while
// wider cells only add candidates that are far away. It binds below nu of about 0.065 with cells of one
// diameter (cell mode) and 0.016 with lists. Never so wide that an axis gets fewer cells than needed.
template <int D>
double cell_width(const Box<D>& box, double min_cell_size, std::size_t particle_count) {
  const double most_cells = std::max(8.0 * static_cast<double>(particle_count), 1024.0);
  double w = std::pow(box.volume() / most_cells, 1.0 / D);
  for (int k = 0; k < D; ++k) w = std::min(w, box.length(k) / cells_needed(k, displaced(box)));
  return std::max(min_cell_size, w);
}

// The cell width, once every axis is known to get the cells it needs (CellGrid counts floor(L / width)
// cells along an axis).
template <int D>
double checked_width(const Box<D>& box, double min_cell_size, std::size_t particle_count) {
  const double width = cell_width(box, min_cell_size, particle_count);
  for (int k = 0; k < D; ++k) {
    const int needed = cells_needed(k, displaced(box));
    if (!(std::floor(box.length(k) / width) >= needed))
      throw InputError(fmt::format("the hard-particle engine needs at least {} cells of width >= {} along {} "
                                   "(the box is {} long): use more particles or a larger box",
                                   needed, min_cell_size, "xyz"[k], box.length(k)));
  }
  return width;
}
} // namespace

template <int D>
void CellLattice<D>::check_fits(const Box<D>& box, double min_cell_size, std::size_t particle_count) {
  (void)checked_width(box, min_cell_size, particle_count);
}

template <int D>
CellLattice<D>::CellLattice(const Box<D>& box, double min_cell_size, std::size_t particle_count)
    : grid_(box, checked_width(box, min_cell_size, particle_count)), sheared_(displaced(box)) {
  count_.assign(grid_.cell_count(), 0);
  slots_.assign(grid_.cell_count() * capacity_, none);
  stencil_.resize(grid_.cell_count());
  coordinates_.resize(grid_.cell_count());
  for (std::uint32_t c = 0; c < cell_count(); ++c) {
    coordinates_[c] = coordinates(c);
    build_stencil(c);
    const int row = coordinates(c)[1];
    if (row == 0 || row == cells(1) - 1) boundary_cells_.push_back(c);
  }
}

template <int D>
std::array<int, D> CellLattice<D>::coordinates(std::uint32_t cell) const {
  std::array<int, D> c{};
  std::size_t rest = cell;
  for (int k = D - 1; k >= 0; --k) {
    c[k] = static_cast<int>(rest % static_cast<std::size_t>(cells(k)));
    rest /= static_cast<std::size_t>(cells(k));
  }
  return c;
}

template <int D>
Vec<D> CellLattice<D>::lower_corner(const std::array<int, D>& c) const {
  Vec<D> lo;
  for (int k = 0; k < D; ++k) lo[k] = -0.5 * cells(k) * width(k) + c[k] * width(k);
  return lo;
}

template <int D>
void CellLattice<D>::grow() {
  const std::uint32_t bigger = 2 * capacity_;
  std::vector<std::uint32_t> slots(count_.size() * bigger, none);
  for (std::size_t c = 0; c < count_.size(); ++c)
    for (std::uint32_t k = 0; k < count_[c]; ++k) slots[c * bigger + k] = slots_[c * capacity_ + k];
  slots_.swap(slots);
  capacity_ = bigger;
}

template <int D>
void CellLattice<D>::insert(std::uint32_t particle, std::uint32_t cell) {
  if (count_[cell] == capacity_) grow();
  slots_[static_cast<std::size_t>(cell) * capacity_ + count_[cell]++] = particle;
}

template <int D>
void CellLattice<D>::remove(std::uint32_t particle, std::uint32_t cell) {
  std::uint32_t* slots = &slots_[static_cast<std::size_t>(cell) * capacity_];
  const std::uint32_t last = --count_[cell];
  for (std::uint32_t k = 0; k <= last; ++k)
    if (slots[k] == particle) {
      slots[k] = slots[last];
      slots[last] = none;
      return;
    }
  assert(false && "particle not in its cell");
}

template <int D>
void CellLattice<D>::renumber(const std::vector<std::uint32_t>& to) {
  for (std::size_t c = 0; c < count_.size(); ++c)
    for (std::uint32_t k = 0; k < count_[c]; ++k) {
      std::uint32_t& slot = slots_[c * capacity_ + k];
      slot = to[slot];
    }
}

template <int D>
void CellLattice<D>::build_stencil(std::uint32_t cell) {
  const std::array<int, D> c = coordinates(cell);
  const int nx = cells(0), ny = cells(1);
  std::vector<std::uint32_t>& out = stencil_[cell];
  out.clear();
  auto emit = [&](int cx, int row) {
    std::array<int, D> n{};
    n[0] = mod(cx, nx);
    n[1] = row;
    if constexpr (D == 3) {
      for (int dz = -1; dz <= 1; ++dz) {
        n[2] = mod(c[2] + dz, cells(2));
        out.push_back(index(n));
      }
    } else {
      out.push_back(index(n));
    }
  };
  for (int dy = -1; dy <= 1; ++dy) {
    const int raw = c[1] + dy;
    if (sheared_ && raw >= ny) { // row 0 seen as the image above, displaced by +offset
      for (int cx = c[0] - 2 - shift_; cx <= c[0] + 1 - shift_; ++cx) emit(cx, 0);
    } else if (sheared_ && raw < 0) { // top row seen as the image below, displaced by -offset
      for (int cx = c[0] - 1 + shift_; cx <= c[0] + 2 + shift_; ++cx) emit(cx, ny - 1);
    } else {
      for (int cx = c[0] - 1; cx <= c[0] + 1; ++cx) emit(cx, mod(raw, ny));
    }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}

template <int D>
void CellLattice<D>::set_shift(int k) {
  shift_ = mod(k, cells(0));
  if (!sheared_) return;
  for (std::uint32_t c : boundary_cells_) build_stencil(c);
}

void cells_new_in(const std::vector<std::uint32_t>& before, const std::vector<std::uint32_t>& now,
                  std::vector<std::uint32_t>& out) {
  out.clear();
  std::set_difference(now.begin(), now.end(), before.begin(), before.end(), std::back_inserter(out));
}

template <int D>
std::vector<std::uint32_t> morton_order(const CellLattice<D>& lattice) {
  const auto cells = static_cast<std::uint32_t>(lattice.cell_count());
  std::vector<std::uint64_t> key(cells);
  std::vector<std::uint32_t> order(cells);
  for (std::uint32_t c = 0; c < cells; ++c) {
    const std::array<int, D> xyz = lattice.coordinates(c);
    std::uint64_t k = 0;
    for (int bit = 0; bit < 21; ++bit)
      for (int a = 0; a < D; ++a) k |= ((static_cast<std::uint64_t>(xyz[a]) >> bit) & 1u) << (D * bit + a);
    key[c] = k;
    order[c] = c;
  }
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return key[a] < key[b]; });
  return order;
}

template class CellLattice<2>;
template class CellLattice<3>;
template std::vector<std::uint32_t> morton_order(const CellLattice<2>&);
template std::vector<std::uint32_t> morton_order(const CellLattice<3>&);

} // namespace bagnold::hard
