#pragma once
// A tiny, fully specified source of test randomness (std::mt19937_64 is specified bit-for-bit; the std
// distributions are not, so we draw doubles from the raw bits ourselves).
#include <cmath>
#include <cstdint>
#include <random>

#include "common/geometry.hpp"

namespace bagnold::test {

class TestRandom {
public:
  explicit TestRandom(std::uint64_t seed) : engine_(seed) {}
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  // Standard normal by Box-Muller (tests only need it to be a fixed, known sequence).
  double normal() {
    const double u1 = 1.0 - uniform(), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * 3.14159265358979323846 * u2);
  }
  template <int D>
  Vec<D> in_box(const Vec<D>& L) {
    Vec<D> x;
    for (int k = 0; k < D; ++k) x[k] = uniform(-0.5, 0.5) * L[k];
    return x;
  }

private:
  std::mt19937_64 engine_;
};

} // namespace bagnold::test
