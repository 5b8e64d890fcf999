#pragma once
// NeighbourTable: the engine's symmetric neighbour lists in one flat array. Particle i owns the row
// rows_[i * stride_ .. (i + 1) * stride_): its length first, then its members, so a list and its length
// share a cache line or two (a std::vector per particle was a pointer chase and a heap block each).
// Rows are fixed-width (16 indices, 64 bytes, or a multiple) and start on cache lines; a list that outgrows its row doubles the width of every row (rare: the width
// settles at the densest neighbourhood's size). Member order is what push/remove make it, exactly as
// with push_back / swap-with-back-and-pop on vectors.
#include <algorithm>
#include <cassert>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "engines/hard_particle/cache_aligned.hpp"

namespace bagnold::hard {

class NeighbourTable {
public:
  void reset(std::size_t n) {
    n_ = n;
    stride_ = 16;
    rows_.assign(n_ * stride_, 0);
  }
  [[nodiscard]] std::size_t particles() const { return n_; }
  [[nodiscard]] std::uint32_t size(std::uint32_t i) const { return rows_[row(i)]; }
  [[nodiscard]] const std::uint32_t* data(std::uint32_t i) const { return &rows_[row(i) + 1]; }
  [[nodiscard]] const std::uint32_t* begin(std::uint32_t i) const { return data(i); }
  [[nodiscard]] const std::uint32_t* end(std::uint32_t i) const { return data(i) + size(i); }
  void clear(std::uint32_t i) { rows_[row(i)] = 0; }
  // Asks for i's row (its first cache line) ahead of use.
  void prefetch(std::uint32_t i) const { __builtin_prefetch(&rows_[row(i)]); }
  void push(std::uint32_t i, std::uint32_t j) {
    if (size(i) + 1 >= stride_) grow();
    std::uint32_t* r = &rows_[row(i)];
    r[1 + r[0]++] = j;
  }
  // Removes j from i's list (it must be there): the last member takes its place.
  void remove(std::uint32_t i, std::uint32_t j) {
    std::uint32_t* r = &rows_[row(i)];
    std::uint32_t* members = r + 1;
    const std::uint32_t last = --r[0];
    std::uint32_t k = 0;
    while (members[k] != j) ++k;
    assert(k <= last && "neighbour lists are symmetric");
    members[k] = members[last];
  }
  [[nodiscard]] std::size_t bytes() const { return rows_.size() * sizeof(std::uint32_t); }
  // Particle i becomes to[i] (a permutation; from is its inverse): rows move and members are renamed,
  // each row keeping its order.
  void renumber(const std::vector<std::uint32_t>& to, const std::vector<std::uint32_t>& from) {
    Rows rows(rows_.size(), 0);
    for (std::size_t k = 0; k < n_; ++k) {
      const std::uint32_t* r = &rows_[from[k] * stride_];
      std::uint32_t* out = &rows[k * stride_];
      out[0] = r[0];
      for (std::uint32_t m = 1; m <= r[0]; ++m) out[m] = to[r[m]];
    }
    rows_.swap(rows);
  }

private:
  [[nodiscard]] std::size_t row(std::uint32_t i) const { return static_cast<std::size_t>(i) * stride_; }
  void grow() {
    const std::size_t wider = 2 * stride_;
    Rows rows(n_ * wider, 0);
    for (std::size_t i = 0; i < n_; ++i) std::copy_n(&rows_[i * stride_], rows_[i * stride_] + 1, &rows[i * wider]);
    rows_.swap(rows);
    stride_ = wider;
  }
  using Rows = std::vector<std::uint32_t, CacheAligned<std::uint32_t>>;
  std::size_t n_ = 0, stride_ = 16;
  Rows rows_;
};

} // namespace bagnold::hard
