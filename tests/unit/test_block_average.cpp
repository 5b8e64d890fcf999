#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include "common/observables/block_average.hpp"
#include "tests/support/test_random.hpp"

using namespace bagnold;

namespace {
// AR(1): x_{k+1} = rho x_k + sqrt(1 - rho^2) z, unit variance, integrated autocorrelation
// (1 + rho) / (1 - rho): the variance of the mean of n samples is (1 + rho) / ((1 - rho) n).
std::vector<double> ar1(test::TestRandom& rng, std::size_t n, double rho) {
  std::vector<double> x(n);
  double value = rng.normal();
  for (auto& xi : x) {
    xi = value;
    value = rho * value + std::sqrt(1 - rho * rho) * rng.normal();
  }
  return x;
}
} // namespace

TEST_CASE("block averaging of correlated samples: unbiased variance and honest coverage", "[block_average]") {
  test::TestRandom rng(21);
  const double rho = 0.9;
  const std::size_t n = 50000, replicas = 300;
  const double true_variance = (1 + rho) / ((1 - rho) * n);
  double mean_error2 = 0.0;
  int covered = 0;
  for (std::size_t r = 0; r < replicas; ++r) {
    const auto x = ar1(rng, n, rho);
    const auto result = block_average(x, 10);
    REQUIRE(result.blocks == 10);
    mean_error2 += result.error * result.error / replicas;
    if (std::abs(result.mean) < 2.262 * result.error) ++covered; // t(9) 95 % quantile
  }
  // error^2 is an unbiased estimate from 9 degrees of freedom: relative spread sqrt(2/9)/sqrt(300) = 2.7 %.
  CHECK(mean_error2 / true_variance == Approx(1.0).margin(4 * std::sqrt(2.0 / 9 / replicas) + 0.01));
  // Coverage of the 95 % t-interval: binomial standard error sqrt(0.95 * 0.05 / 300) = 1.3 %.
  CHECK(covered / double(replicas) == Approx(0.95).margin(4 * 0.0126));
}

TEST_CASE("block averaging of independent samples gives sigma / sqrt(n)", "[block_average]") {
  test::TestRandom rng(22);
  std::vector<double> x(100000);
  for (auto& xi : x) xi = 5.0 + 2.0 * rng.normal();
  const auto r = block_average(x, 20);
  CHECK(r.mean == Approx(5.0).margin(5 * 2.0 / std::sqrt(1e5)));
  // The estimate from 20 blocks is uncertain by 1/sqrt(2 * 19) = 16 %.
  CHECK(r.error == Approx(2.0 / std::sqrt(1e5)).epsilon(4 * 0.16));
}

TEST_CASE("block averaging edge cases", "[block_average]") {
  const std::vector<double> none;
  CHECK(std::isnan(block_average(none).mean));
  const std::vector<double> one{3.0};
  const auto r1 = block_average(one);
  CHECK(r1.mean == 3.0);
  CHECK(std::isnan(r1.error));
  // A remainder is dropped from the start, so the latest samples count.
  const std::vector<double> eleven{100, 1, 1, 1, 1, 1, 3, 3, 3, 3, 3};
  const auto r = block_average(eleven, 2);
  CHECK(r.mean == Approx(2.0));
  CHECK(r.error == Approx(1.0));
  REQUIRE_THROWS_AS(block_average(eleven, 1), std::invalid_argument);
  BlockAverager avg;
  for (double v : eleven) avg.add(v);
  CHECK(avg.result(2).mean == Approx(2.0));
}
