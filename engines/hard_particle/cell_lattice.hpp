#pragma once
// CellLattice<D>: the event-driven engine's cells. The geometry (cells per side, widths, cell of a
// point, cell index) is CellGrid's; what this adds is what an event-driven code needs and CellGrid's
// build-once binning does not give:
//   - membership that changes one particle at a time (cell crossings), in fixed-capacity slots per cell
//     (grown when a cell overflows), so that the candidates of a stencil are gathered without a
//     data-dependent branch: the engine's candidate loop then runs straight, where walking lists of
//     0, 1 or 2 particles per cell mispredicted a branch per cell;
//   - neighbour-cell tables that stay valid over a time interval while the Lees-Edwards offset moves.
//
// Sheared stencil. A particle in column c of the top row meets the bottom row through the image
// above, displaced by +offset: with offset in [k w, (k + 1) w] (w the column width) its partners lie
// in columns c - 2 - k .. c + 1 - k. Symmetrically the bottom row sees the top row through the image
// below in columns c - 1 + k .. c + 2 + k. So the tables depend only on the integer shift k and change
// when the offset crosses a multiple of w (the engine's Lees-Edwards stencil event, which then predicts
// against the cells that came into view).
//
// Requirements (checked, InputError): at least 4 cells in every direction and 5 in x under shear. With
// fewer, one column would be in every stencil, a pair could meet through another periodic image
// without either particle entering a new cell, and that collision would be missed.
#include <array>
#include <cassert>
#include <cstdint>
#include <cstring>
#include <vector>

#include "common/cell_grid.hpp"

namespace bagnold::hard {

template <int D>
class CellLattice {
public:
  static constexpr std::uint32_t none = 0xffffffffu;

  // Cells at least min_cell_size wide (the largest contact distance), wider in a dilute box so that there
  // are at most about 8 cells a particle (at least 1024; cell_lattice.cpp). The boundary rows are treated
  // as sheared when the box shears or has a non-zero offset.
  CellLattice(const Box<D>& box, double min_cell_size, std::size_t particle_count);
  // Throws the InputError the constructor would (too few cells along an axis), without building anything.
  static void check_fits(const Box<D>& box, double min_cell_size, std::size_t particle_count);

  [[nodiscard]] const CellGrid<D>& grid() const { return grid_; }
  // Whether the y-images are displaced (shear, or a fixed non-zero offset).
  [[nodiscard]] bool sheared() const { return sheared_; }
  [[nodiscard]] int cells(int axis) const { return grid_.cells_per_side()[axis]; }
  [[nodiscard]] double width(int axis) const { return grid_.cell_size()[axis]; }
  [[nodiscard]] std::size_t cell_count() const { return count_.size(); }
  [[nodiscard]] std::uint32_t index(const std::array<int, D>& c) const {
    return static_cast<std::uint32_t>(grid_.cell_index(c));
  }
  [[nodiscard]] std::array<int, D> coordinates(std::uint32_t cell) const;
  // Lower corner of a cell, in box coordinates.
  [[nodiscard]] Vec<D> lower_corner(const std::array<int, D>& c) const;

  // Membership.
  void insert(std::uint32_t particle, std::uint32_t cell);
  void remove(std::uint32_t particle, std::uint32_t cell);
  template <class F>
  void for_each_in_cell(std::uint32_t cell, F&& f) const {
    const std::uint32_t* slots = &slots_[static_cast<std::size_t>(cell) * capacity_];
    for (std::uint32_t k = 0; k < count_[cell]; ++k) f(slots[k]);
  }
  [[nodiscard]] std::uint32_t occupancy(std::uint32_t cell) const { return count_[cell]; }
  // Particle i becomes to[i] (a permutation): members are renamed in place, slot order unchanged.
  void renumber(const std::vector<std::uint32_t>& to);

  // Writes the particles of the given cells to out (which must hold cells.size() * capacity()
  // entries) and returns how many there are. Whole slot blocks are copied and the write position moves
  // by the occupancy, so no branch depends on the occupancy.
  std::size_t gather(const std::vector<std::uint32_t>& cells, std::uint32_t* out) const {
    // Locals: stores through `out` could alias the members, which kept the copy from being unrolled.
    const std::size_t cap = capacity_;
    const std::uint32_t* slots = slots_.data();
    const std::uint32_t* count = count_.data();
    std::size_t n = 0;
    // The capacity is a multiple of four: fixed 16-byte pieces are inlined moves, where one memcpy of
    // the whole block was a library call per cell.
    for (std::uint32_t c : cells) {
      const std::uint32_t* from = slots + c * cap;
      for (std::size_t k = 0; k < cap; k += 4) std::memcpy(out + n + k, from + k, 4 * sizeof(std::uint32_t));
      n += count[c];
    }
    return n;
  }
  [[nodiscard]] std::uint32_t capacity() const { return capacity_; }
  // coordinates(cell) from a table (no divisions).
  [[nodiscard]] const std::array<int, D>& coordinates_of(std::uint32_t cell) const { return coordinates_[cell]; }
  // Whether the stencil of the cell at c is the plain 3^D product that gather_around walks: always without
  // shear, and under shear off the top and bottom rows.
  [[nodiscard]] bool plain_stencil(const std::array<int, D>& c) const {
    return !sheared_ || (c[1] != 0 && c[1] != cells(1) - 1);
  }

  // gather(stencil(index(c)), out) of an unsheared lattice, without reading the stored stencil: its 3^D
  // cells are the products of each axis's three neighbour coordinates, and sorted by index they are
  // those coordinates sorted per axis, taken in index order (the index is lexicographic in x, y, z; at
  // least 4 cells per side, so no repeats). The stored list was a dependent load (its header, then its
  // data, a few hundred kB in all) on the way to every shell exit's candidates.
  // Also valid on a sheared lattice away from its boundary rows (see plain_stencil).
  std::size_t gather_around(const std::array<int, D>& c, std::uint32_t* out) const {
    assert(plain_stencil(c) && "a sheared lattice's boundary stencils are not products");
    std::array<std::array<std::uint32_t, 3>, D> axis{};
    for (int k = 0; k < D; ++k) {
      const int n = cells(k), x = c[k];
      const std::array<int, 3> sorted = x == 0       ? std::array<int, 3>{0, 1, n - 1}
                                        : x == n - 1 ? std::array<int, 3>{0, n - 2, n - 1}
                                                     : std::array<int, 3>{x - 1, x, x + 1};
      for (int m = 0; m < 3; ++m) axis[k][m] = static_cast<std::uint32_t>(sorted[m]);
    }
    const std::size_t cap = capacity_;
    const std::uint32_t* slots = slots_.data();
    const std::uint32_t* count = count_.data();
    std::size_t n = 0;
    auto take = [&](std::uint32_t cell) {
      const std::uint32_t* from = slots + cell * cap;
      for (std::size_t k = 0; k < cap; k += 4) std::memcpy(out + n + k, from + k, 4 * sizeof(std::uint32_t));
      n += count[cell];
    };
    const auto ny = static_cast<std::uint32_t>(cells(1));
    for (std::uint32_t x : axis[0])
      for (std::uint32_t y : axis[1]) {
        if constexpr (D == 3) {
          const auto nz = static_cast<std::uint32_t>(cells(2));
          for (std::uint32_t z : axis[2]) take((x * ny + y) * nz + z);
        } else {
          take(x * ny + y);
        }
      }
    return n;
  }

  // Neighbour cells of a cell (sorted, no repeats), valid for the current integer shift.
  [[nodiscard]] const std::vector<std::uint32_t>& stencil(std::uint32_t cell) const { return stencil_[cell]; }
  // Integer Lees-Edwards shift k = floor(offset / w_x) the tables are built for.
  [[nodiscard]] int shift() const { return shift_; }
  // Rebuilds the boundary rows' tables for shift k (mod cells in x).
  void set_shift(int k);
  // Cells of the top and bottom rows (their tables are the ones set_shift changes).
  [[nodiscard]] const std::vector<std::uint32_t>& boundary_cells() const { return boundary_cells_; }

private:
  void build_stencil(std::uint32_t cell);

  CellGrid<D> grid_;
  bool sheared_;
  int shift_ = 0;
  void grow();

  std::uint32_t capacity_ = 4; // a multiple of 4 (doubled when a cell overflows): gather relies on it
  std::vector<std::uint32_t> count_;
  std::vector<std::uint32_t> slots_; // cell c owns slots_[c * capacity_ .. (c + 1) * capacity_)
  std::vector<std::vector<std::uint32_t>> stencil_;
  std::vector<std::array<int, D>> coordinates_;
  std::vector<std::uint32_t> boundary_cells_;
};

// Cells in `now` that are not in `before` (both sorted): where a particle must look after its
// stencil changed.
void cells_new_in(const std::vector<std::uint32_t>& before, const std::vector<std::uint32_t>& now,
                  std::vector<std::uint32_t>& out);

// The lattice's cells along the Morton (Z) curve of their coordinates: a cell's neighbours along every
// axis, not only the fastest one, then lie close on the curve (the engine's storage order).
template <int D>
std::vector<std::uint32_t> morton_order(const CellLattice<D>& lattice);

extern template class CellLattice<2>;
extern template class CellLattice<3>;

} // namespace bagnold::hard
