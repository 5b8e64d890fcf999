#include "common/observables/block_average.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace bagnold {

MeanAndError block_average(std::span<const double> samples, std::size_t n_blocks) {
  if (n_blocks < 2) throw std::invalid_argument("block_average needs at least two blocks");
  MeanAndError r;
  r.samples = samples.size();
  if (samples.empty()) {
    r.mean = r.error = NAN;
    return r;
  }
  const std::size_t blocks = std::min(n_blocks, samples.size());
  const std::size_t length = samples.size() / blocks;
  const std::size_t skip = samples.size() - blocks * length;
  std::vector<double> means(blocks, 0.0);
  for (std::size_t b = 0; b < blocks; ++b) {
    double sum = 0.0;
    for (std::size_t k = 0; k < length; ++k) sum += samples[skip + b * length + k];
    means[b] = sum / static_cast<double>(length);
  }
  double mean = 0.0;
  for (double m : means) mean += m;
  mean /= static_cast<double>(blocks);
  double var = 0.0;
  for (double m : means) var += (m - mean) * (m - mean);
  r.mean = mean;
  r.blocks = blocks;
  r.error = blocks >= 2 ? std::sqrt(var / static_cast<double>(blocks - 1) / static_cast<double>(blocks)) : NAN;
  return r;
}

} // namespace bagnold
