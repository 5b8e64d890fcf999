#pragma once
// Random: the one seeded generator of bagnold, with its own distributions.
//
// Why our own: the std:: distributions (uniform_real_distribution, normal_distribution, ...) are not
// specified bit-for-bit and differ between standard libraries, so a run would not be reproducible
// across compilers. Everything here is defined exactly:
//   engine     xoshiro256** 1.0 (Blackman & Vigna 2018, "Scrambled linear pseudorandom number
//              generators"), period 2^256 - 1;
//   seeding    SplitMix64 (Steele, Lea & Flood 2014) started at seed XOR mix64(stream), where mix64 is
//              the SplitMix64 output function; its first four outputs are the xoshiro state. Stream 0 is
//              the authors' recommended seeding of xoshiro from a 64-bit seed; other streams start the
//              SplitMix64 sequence at an unrelated point, so one user seed gives many independent
//              streams (e.g. one per case of a study, or one per purpose inside a case);
//   uniform()  the top 53 bits scaled by 2^-53: every double k 2^-53 in [0, 1) equally likely;
//   uniform_index(n)  Lemire (2019) multiply-shift with rejection: exactly uniform on {0..n-1};
//   normal()   Marsaglia polar method (Marsaglia & Bray 1964). It makes values in pairs; the second is
//              cached and is part of state(), so a restored generator continues identically.
// next_u64(), uniform() and uniform_index() are bit-identical on every platform. normal() uses
// std::log, which IEEE 754 does not require to be correctly rounded, so its last bit may differ
// between C libraries (it does not between runs or builds on one platform).
#include <array>
#include <cstdint>

#include "common/geometry.hpp"

namespace bagnold {

// Everything needed to continue a sequence exactly: save it in checkpoints.
struct RandomState {
  std::array<std::uint64_t, 4> s{};
  bool has_cached_normal = false;
  double cached_normal = 0.0;

  friend bool operator==(const RandomState&, const RandomState&) = default;
};

class Random {
public:
  explicit Random(std::uint64_t seed, std::uint64_t stream = 0);

  // Next raw 64-bit output of xoshiro256**.
  std::uint64_t next_u64() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  // Uniform on [0, 1).
  double uniform() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }
  // a + (b - a) u: uniform between a and b (b itself can come out only through rounding).
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  // Uniform integer in [0, n), n >= 1 (throws std::invalid_argument for n = 0).
  std::uint64_t uniform_index(std::uint64_t n);
  // Standard normal N(0, 1).
  double normal();
  // D independent standard normal components.
  template <int D>
  Vec<D> normal_vector() {
    Vec<D> v;
    for (int k = 0; k < D; ++k) v[k] = normal();
    return v;
  }

  [[nodiscard]] RandomState state() const { return {s_, has_cached_normal_, cached_normal_}; }
  // Restores a saved state. Throws InputError for the all-zero engine state, which xoshiro can never
  // reach and from which it would output zeros for ever (a corrupt checkpoint).
  void set_state(const RandomState& state);

  // What the generator was constructed from (kept for the record; set_state does not change them).
  [[nodiscard]] std::uint64_t seed() const { return seed_; }
  [[nodiscard]] std::uint64_t stream() const { return stream_; }

private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

  std::array<std::uint64_t, 4> s_{};
  bool has_cached_normal_ = false;
  double cached_normal_ = 0.0;
  std::uint64_t seed_;
  std::uint64_t stream_;
};

} // namespace bagnold
