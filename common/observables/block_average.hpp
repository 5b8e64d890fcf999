#pragma once
// Block averaging: the mean of a correlated time series and its standard error. The series is cut
// into n_blocks contiguous blocks of equal length (a remainder at the start is dropped, so the
// latest samples always count); if the blocks are longer than the correlation time their means are
// independent and error = std(block means) / sqrt(n_blocks) (Flyvbjerg & Petersen 1989).
// With n_blocks = 10 the error estimate itself is uncertain by about 1/sqrt(2 (n_blocks - 1)) = 24 %.
#include <cstddef>
#include <span>
#include <vector>

namespace bagnold {

struct MeanAndError {
  double mean = 0.0;
  double error = 0.0; // NaN with fewer than two blocks
  std::size_t blocks = 0;
  std::size_t samples = 0;
};

inline constexpr std::size_t default_block_count = 10;

// Throws std::invalid_argument if n_blocks < 2.
MeanAndError block_average(std::span<const double> samples, std::size_t n_blocks = default_block_count);

// A named series of samples, averaged when the run ends.
class BlockAverager {
public:
  void add(double sample) { samples_.push_back(sample); }
  [[nodiscard]] std::size_t size() const { return samples_.size(); }
  [[nodiscard]] const std::vector<double>& samples() const { return samples_; }
  [[nodiscard]] MeanAndError result(std::size_t n_blocks = default_block_count) const {
    return block_average(samples_, n_blocks);
  }
  void clear() { samples_.clear(); }

private:
  std::vector<double> samples_;
};

} // namespace bagnold
