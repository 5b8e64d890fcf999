#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include <catch2/catch.hpp>

#include "common/errors.hpp"
#include "common/random.hpp"

using namespace bagnold;

// Golden values below were produced by an independent Python 3 implementation written from the
// published algorithm descriptions (SplitMix64: Steele, Lea & Flood 2014; xoshiro256**: Blackman &
// Vigna 2018; Lemire 2019; Marsaglia polar), with Python's unbounded integers, not from this code:
//
//   M = (1 << 64) - 1
//   def mix(z):
//       z = ((z ^ (z >> 30)) * 0xbf58476d1ce4e5b9) & M
//       z = ((z ^ (z >> 27)) * 0x94d049bb133111eb) & M
//       return z ^ (z >> 31)
//   def rotl(x, k): return ((x << k) | (x >> (64 - k))) & M
//   class X:
//       def __init__(self, seed, stream=0):
//           x = seed ^ mix(stream); self.s = []
//           for _ in range(4):
//               x = (x + 0x9e3779b97f4a7c15) & M; self.s.append(mix(x))
//       def next(self):
//           s = self.s; r = (rotl((s[1] * 5) & M, 7) * 9) & M; t = (s[1] << 17) & M
//           s[2] ^= s[0]; s[3] ^= s[1]; s[1] ^= s[2]; s[0] ^= s[3]; s[2] ^= t; s[3] = rotl(s[3], 45)
//           return r
//       def uniform(self): return (self.next() >> 11) * 2.0**-53
//       def index(self, n):
//           m = self.next() * n
//           if (m & M) < n:
//               t = ((1 << 64) - n) % n
//               while (m & M) < t: m = self.next() * n
//           return m >> 64
//       def normal(self):
//           while True:
//               u = 2 * self.uniform() - 1; v = 2 * self.uniform() - 1; s = u*u + v*v
//               if 0 < s < 1: break
//           f = math.sqrt(-2 * math.log(s) / s); return u * f, v * f
//
// Two values are also published by the algorithms' authors and reproduced by that script:
// SplitMix64 from state 0 first gives 0xe220a8397b1dcdaf, and xoshiro256** from state {1, 2, 3, 4}
// gives 11520, 0, 1509978240.

TEST_CASE("xoshiro256** from state {1,2,3,4} gives the published first outputs", "[random]") {
  Random rng(0);
  RandomState st;
  st.s = {1, 2, 3, 4};
  rng.set_state(st);
  CHECK(rng.next_u64() == 11520u);
  CHECK(rng.next_u64() == 0u);
  CHECK(rng.next_u64() == 1509978240u);
}

TEST_CASE("seeding through SplitMix64 matches the independent reference", "[random]") {
  // Stream 0 of seed 0: the xoshiro state is the first four SplitMix64 outputs from 0, the first of
  // which is the published 0xe220a8397b1dcdaf.
  CHECK(Random(0).state().s[0] == 0xe220a8397b1dcdafULL);

  Random a(12345);
  const std::array<std::uint64_t, 5> a_expected = {0xbe6a36374160d49bULL, 0x214aaa0637a688c6ULL, 0xf69d16de9954d388ULL,
                                                   0x0c60048c4e96e033ULL, 0x8e2076aeed51c648ULL};
  for (auto e : a_expected) CHECK(a.next_u64() == e);

  Random b(12345, 7);
  const std::array<std::uint64_t, 5> b_expected = {0x3da1e138cc6d04b4ULL, 0xebb36882f88ded21ULL, 0xb04b432aa9270b4fULL,
                                                   0xcca654dec017ac06ULL, 0xde354bea0e9bbccdULL};
  for (auto e : b_expected) CHECK(b.next_u64() == e);

  Random c(0);
  CHECK(c.next_u64() == 0x99ec5f36cb75f2b4ULL);
  CHECK(c.next_u64() == 0xbf6e1f784956452aULL);
  CHECK(c.next_u64() == 0x1a5f849d4933e6e0ULL);

  CHECK(a.seed() == 12345u);
  CHECK(a.stream() == 0u);
  CHECK(b.stream() == 7u);
}

TEST_CASE("uniform, uniform_index and normal match the independent reference", "[random]") {
  Random u(2024);
  CHECK(u.uniform() == 0x1.c90e2b427aee0p-5);
  CHECK(u.uniform() == 0x1.906fe7dd14f42p-1);
  CHECK(u.uniform() == 0x1.272314b15ee50p-4);

  Random k(2024);
  const std::array<std::uint64_t, 8> small = {0, 7, 0, 1, 7, 2, 3, 2};
  for (auto e : small) CHECK(k.uniform_index(10) == e);
  // A large n, where rejection happens with probability near 1/3: exercises the 128-bit product.
  Random big(2024);
  const std::array<std::uint64_t, 4> large = {167378667, 2346311324, 216164820, 479147611};
  for (auto e : large) CHECK(big.uniform_index(3000000007ULL) == e);

  // normal() goes through std::log, not guaranteed correctly rounded: compare to a few ulps.
  Random n(99);
  const std::array<double, 4> normals = {-1.9433183975157287, 0.8220462371144646, -0.346085395080965,
                                         1.0106106699134692};
  for (double e : normals) CHECK(n.normal() == Approx(e).epsilon(1e-14));
}

TEST_CASE("the same seed and stream reproduce the sequence, other seeds and streams differ", "[random]") {
  Random a(7, 3), b(7, 3), other_seed(8, 3), other_stream(7, 4);
  int same_seed_matches = 0, stream_matches = 0;
  for (int i = 0; i < 1000; ++i) {
    const std::uint64_t x = a.next_u64();
    REQUIRE(b.next_u64() == x);
    same_seed_matches += other_seed.next_u64() == x;
    stream_matches += other_stream.next_u64() == x;
  }
  CHECK(same_seed_matches == 0);
  CHECK(stream_matches == 0);

  // Streams 0..63 of one seed start in 64 different states.
  std::vector<RandomState> starts;
  for (std::uint64_t s = 0; s < 64; ++s) starts.push_back(Random(1, s).state());
  for (std::size_t i = 0; i < starts.size(); ++i)
    for (std::size_t j = i + 1; j < starts.size(); ++j) REQUIRE(starts[i].s != starts[j].s);
}

TEST_CASE("state save and restore continue the identical sequence, cached normal included", "[random]") {
  Random rng(42, 1);
  for (int i = 0; i < 17; ++i) rng.next_u64();
  (void)rng.normal(); // leaves the second value of the pair cached
  const RandomState saved = rng.state();
  REQUIRE(saved.has_cached_normal);

  std::vector<double> first;
  first.reserve(14);
  for (int i = 0; i < 9; ++i) first.push_back(rng.normal());
  for (int i = 0; i < 5; ++i) first.push_back(rng.uniform());

  Random restored(0); // any seed: the state decides
  restored.set_state(saved);
  CHECK(restored.state() == saved);
  for (std::size_t i = 0; i < 9; ++i) REQUIRE(restored.normal() == first[i]);
  for (std::size_t i = 9; i < first.size(); ++i) REQUIRE(restored.uniform() == first[i]);

  // Dropping the cached value would shift the sequence: the cache is really part of the state.
  RandomState no_cache = saved;
  no_cache.has_cached_normal = false;
  Random shifted(0);
  shifted.set_state(no_cache);
  CHECK(shifted.normal() != first[0]);
}

TEST_CASE("invalid uses are rejected", "[random]") {
  Random rng(1);
  CHECK_THROWS_AS(rng.uniform_index(0), std::invalid_argument);
  RandomState zero;
  CHECK_THROWS_WITH(rng.set_state(zero), Catch::Contains("random.state"));
  CHECK_THROWS_AS(rng.set_state(zero), InputError);
  CHECK(rng.uniform_index(1) == 0u);
}

TEST_CASE("uniform has mean 1/2 and variance 1/12 within 5 standard errors", "[random][statistics]") {
  Random rng(2718);
  const int n = 1000000;
  double sum = 0.0, sum2 = 0.0, lo = 1.0, hi = 0.0;
  for (int i = 0; i < n; ++i) {
    const double u = rng.uniform();
    sum += u;
    sum2 += u * u;
    lo = std::min(lo, u);
    hi = std::max(hi, u);
  }
  const double mean = sum / n;
  const double var = sum2 / n - mean * mean;
  // Standard errors: sqrt(var / n) for the mean, sqrt((mu4 - sigma^4) / n) for the variance, with
  // mu4 = 1/80 and sigma^4 = 1/144 for the uniform distribution.
  CHECK(std::abs(mean - 0.5) < 5.0 * std::sqrt(1.0 / 12.0 / n));
  CHECK(std::abs(var - 1.0 / 12.0) < 5.0 * std::sqrt((1.0 / 80.0 - 1.0 / 144.0) / n));
  CHECK(lo >= 0.0);
  CHECK(hi < 1.0);

  Random ab(3);
  for (int i = 0; i < 1000; ++i) {
    const double x = ab.uniform(-2.5, 4.0);
    REQUIRE(x >= -2.5);
    REQUIRE(x <= 4.0);
  }
}

TEST_CASE("normal has mean 0, variance 1 and kurtosis 3 within 5 standard errors", "[random][statistics]") {
  Random rng(31415);
  const int n = 1000000;
  double m1 = 0.0, m2 = 0.0, m4 = 0.0;
  for (int i = 0; i < n; ++i) {
    const double x = rng.normal();
    m1 += x;
    m2 += x * x;
    m4 += x * x * x * x;
  }
  m1 /= n;
  m2 /= n;
  m4 /= n;
  // For N(0,1): se(mean) = 1/sqrt(n), se(variance) = sqrt(2/n), se(kurtosis) = sqrt(24/n).
  CHECK(std::abs(m1) < 5.0 / std::sqrt(n));
  CHECK(std::abs(m2 - 1.0) < 5.0 * std::sqrt(2.0 / n));
  CHECK(std::abs(m4 / (m2 * m2) - 3.0) < 5.0 * std::sqrt(24.0 / n));
}

TEMPLATE_TEST_CASE_SIG("normal_vector has independent unit-variance components", "[random][statistics]", ((int D), D),
                       2, 3) {
  Random rng(77, static_cast<std::uint64_t>(D));
  const int n = 200000;
  Mat<D> second = Mat<D>::Zero();
  for (int i = 0; i < n; ++i) {
    const Vec<D> v = rng.normal_vector<D>();
    second += v * v.transpose();
  }
  second /= n;
  // Diagonal: se sqrt(2/n); off-diagonal (product of independent normals, variance 1): se sqrt(1/n).
  for (int a = 0; a < D; ++a)
    for (int b = 0; b < D; ++b) {
      const double expected = a == b ? 1.0 : 0.0;
      const double se = a == b ? std::sqrt(2.0 / n) : std::sqrt(1.0 / n);
      CHECK(std::abs(second(a, b) - expected) < 5.0 * se);
    }
}

TEST_CASE("uniform_index passes a chi-square test on 10 bins", "[random][statistics]") {
  Random rng(161803);
  const int bins = 10;
  const int n = 1000000;
  std::array<long, bins> counts{};
  for (int i = 0; i < n; ++i) {
    const std::uint64_t k = rng.uniform_index(bins);
    REQUIRE(k < static_cast<std::uint64_t>(bins));
    ++counts[k];
  }
  const double expected = static_cast<double>(n) / bins;
  double chi2 = 0.0;
  for (long c : counts) chi2 += (static_cast<double>(c) - expected) * (static_cast<double>(c) - expected) / expected;
  // 9 degrees of freedom: P(chi2 > 27.88) = 0.001 for a uniform generator.
  CHECK(chi2 < 27.88);

  // A range where plain modulo would be visibly biased: n = 3 * 2^62 (2^64 mod n = 2^62).
  // Then 2/3 of the mass belongs below 2^63 = n * 2/3 when uniform; modulo reduction would put 3/4 there.
  const std::uint64_t wide = 3ULL << 62;
  const int m = 200000;
  int below = 0;
  for (int i = 0; i < m; ++i) below += rng.uniform_index(wide) < (1ULL << 63);
  const double p = 2.0 / 3.0;
  CHECK(std::abs(below / static_cast<double>(m) - p) < 5.0 * std::sqrt(p * (1 - p) / m));
}
