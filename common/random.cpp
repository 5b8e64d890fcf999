#include "common/random.hpp"

#include <cmath>
#include <stdexcept>

#include "common/errors.hpp"

namespace bagnold {

namespace {
constexpr std::uint64_t golden_gamma = 0x9e3779b97f4a7c15ULL; // SplitMix64 increment, 2^64 / phi

// SplitMix64 output function (Stafford's "Mix13" variant of the MurmurHash3 finaliser): a bijection
// of the 64-bit integers, so distinct streams give distinct starting points.
std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// Full 128-bit product a * b as (high, low) words, in portable 32-bit pieces (no __int128, which
// -Wpedantic rejects).
void multiply_128(std::uint64_t a, std::uint64_t b, std::uint64_t& high, std::uint64_t& low) {
  const std::uint64_t a_lo = a & 0xffffffffULL, a_hi = a >> 32;
  const std::uint64_t b_lo = b & 0xffffffffULL, b_hi = b >> 32;
  const std::uint64_t ll = a_lo * b_lo;
  const std::uint64_t lh = a_lo * b_hi;
  const std::uint64_t hl = a_hi * b_lo;
  const std::uint64_t hh = a_hi * b_hi;
  const std::uint64_t middle = (ll >> 32) + (lh & 0xffffffffULL) + (hl & 0xffffffffULL);
  low = (middle << 32) | (ll & 0xffffffffULL);
  high = hh + (lh >> 32) + (hl >> 32) + (middle >> 32);
}
} // namespace

Random::Random(std::uint64_t seed, std::uint64_t stream) : seed_(seed), stream_(stream) {
  // mix64(0) = 0, so stream 0 is plain SplitMix64 seeding. The four SplitMix64 outputs come from four
  // distinct inputs through a bijection, so at most one is zero and the state is never all zero.
  std::uint64_t x = seed ^ mix64(stream);
  for (auto& word : s_) {
    x += golden_gamma;
    word = mix64(x);
  }
}

std::uint64_t Random::uniform_index(std::uint64_t n) {
  if (n == 0) throw std::invalid_argument("Random::uniform_index(n) needs n >= 1");
  // Lemire (2019), "Fast random integer generation in an interval": the high word of x * n is
  // uniform on [0, n) once the low words below 2^64 mod n (the excess that would bias it) are rejected.
  std::uint64_t high = 0, low = 0;
  multiply_128(next_u64(), n, high, low);
  if (low < n) {
    const std::uint64_t threshold = (0 - n) % n; // 2^64 mod n
    while (low < threshold) multiply_128(next_u64(), n, high, low);
  }
  return high;
}

double Random::normal() {
  if (has_cached_normal_) {
    has_cached_normal_ = false;
    return cached_normal_;
  }
  // Marsaglia polar method: (u, v) uniform in the unit disk, s = u^2 + v^2; then u f and v f with
  // f = sqrt(-2 ln s / s) are two independent standard normals. Accepts pi/4 of the draws.
  double u = 0.0, v = 0.0, s = 0.0;
  do {
    u = 2.0 * uniform() - 1.0;
    v = 2.0 * uniform() - 1.0;
    s = u * u + v * v;
  } while (s >= 1.0 || s == 0.0);
  const double f = std::sqrt(-2.0 * std::log(s) / s);
  cached_normal_ = v * f;
  has_cached_normal_ = true;
  return u * f;
}

void Random::set_state(const RandomState& state) {
  if (state.s[0] == 0 && state.s[1] == 0 && state.s[2] == 0 && state.s[3] == 0)
    fail_input("random.state", "0 0 0 0", "a xoshiro256** state with at least one non-zero word");
  s_ = state.s;
  has_cached_normal_ = state.has_cached_normal;
  cached_normal_ = state.has_cached_normal ? state.cached_normal : 0.0;
}

} // namespace bagnold
