#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "common/errors.hpp"
#include "studies/classification.hpp"
#include "tests/support/test_random.hpp"

using namespace bagnold;
using namespace bagnold::studies;

namespace {

// A soft point whose stresses are given relative to a hard reference of tau* = p* = 1 (so
// delta_tau = tau - 1 exactly), with a flat-or-not elastic stress and an enduring fraction.
SoftPoint soft(double kstar, Measured tau, Measured p, Measured tau_elastic, double enduring = 0.0) {
  SoftPoint s;
  s.kstar = kstar;
  s.ok = true;
  s.tau_bagnold = tau;
  s.p_bagnold = p;
  s.tau_elastic = tau_elastic;
  s.enduring_stress_fraction = enduring;
  return s;
}

// An inertial-looking point: elastic stress ~ 1/k* (slope -1), little enduring stress.
SoftPoint soft_inertial(double kstar, double tau, double tau_error = 0.0) {
  return soft(kstar, {tau, tau_error}, {1.0, 0.0}, {tau / kstar, 0.0}, 0.1);
}

HardReference hard_ok(double tau = 1.0, double p = 1.0) {
  HardReference h;
  h.ok = true;
  h.state = "ok";
  h.tau_bagnold = {tau, 0.0};
  h.p_bagnold = {p, 0.0};
  return h;
}

HardReference hard_failed(const std::string& state) {
  HardReference h;
  h.ok = false;
  h.state = state;
  h.tau_bagnold = {1.0, 0.0}; // numbers that would give finite deltas if they were used
  h.p_bagnold = {1.0, 0.0};
  return h;
}

// A classified point with a given delta, for the boundary tests.
ClassifiedPoint with_delta(double kstar, double delta, double error = 0.0) {
  ClassifiedPoint c;
  c.kstar = kstar;
  c.delta = {delta, error};
  return c;
}

ClassificationRules rules_with(double tolerance, double multiplier) {
  ClassificationRules r;
  r.tolerance = tolerance;
  r.error_multiplier = multiplier;
  return r;
}

const ClassifiedPoint& at(const std::vector<ClassifiedPoint>& series, double kstar) {
  const auto it = std::find_if(series.begin(), series.end(), [&](const auto& c) { return c.kstar == kstar; });
  REQUIRE(it != series.end());
  return *it;
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

} // namespace

// ---- ratio_minus_one ---------------------------------------------------------------------------

TEST_CASE("ratio_minus_one gives a/b - 1 and the propagated relative error", "[classification]") {
  // 2.2 / 2 = 1.1: mean 0.1, error 1.1 sqrt(0.05^2 + 0.05^2) = 0.0777817459...
  const auto r1 = ratio_minus_one({2.2, 0.11}, {2.0, 0.1});
  CHECK(r1.mean == Approx(0.1).epsilon(1e-12));
  CHECK(r1.error == Approx(0.07778174593052023).epsilon(1e-12));
  // 3 / 4 = 0.75: mean -0.25, error 0.75 sqrt(0.1^2 + 0.05^2) = 0.0838525491...
  const auto r2 = ratio_minus_one({3.0, 0.3}, {4.0, 0.2});
  CHECK(r2.mean == Approx(-0.25).epsilon(1e-12));
  CHECK(r2.error == Approx(0.08385254915624212).epsilon(1e-12));
  // Only one side uncertain: the relative error of that side times the ratio.
  const auto r3 = ratio_minus_one({1.07, 0.03}, {1.0, 0.0});
  CHECK(r3.mean == Approx(0.07).epsilon(1e-12));
  CHECK(r3.error == Approx(0.03).epsilon(1e-12));
}

TEST_CASE("ratio_minus_one keeps the error non-negative for a negative ratio and finite for a zero numerator",
          "[classification]") {
  // 1 / -2 = -0.5: mean -1.5, error 0.5 sqrt(0.1^2 + 0.1^2) = 0.0707106781...
  const auto r = ratio_minus_one({1.0, 0.1}, {-2.0, 0.2});
  CHECK(r.mean == Approx(-1.5).epsilon(1e-12));
  CHECK(r.error == Approx(0.07071067811865475).epsilon(1e-12));
  // a = 0: the error is ea / |b| (the limit of the formula), not NaN.
  const auto z = ratio_minus_one({0.0, 0.1}, {2.0, 0.1});
  CHECK(z.mean == Approx(-1.0).epsilon(1e-12));
  CHECK(z.error == Approx(0.05).epsilon(1e-12));
}

TEST_CASE("ratio_minus_one gives NaN for NaN input or a zero denominator", "[classification]") {
  CHECK(std::isnan(ratio_minus_one({NAN, 0.1}, {1.0, 0.1}).mean));
  CHECK(std::isnan(ratio_minus_one({NAN, 0.1}, {1.0, 0.1}).error));
  CHECK(std::isnan(ratio_minus_one({1.0, 0.1}, {NAN, 0.1}).mean));
  CHECK(std::isnan(ratio_minus_one({1.0, 0.1}, {0.0, 0.1}).mean));
  CHECK(std::isnan(ratio_minus_one({1.0, 0.1}, {0.0, 0.1}).error));
  // An unknown error leaves the mean known and the error unknown.
  const auto e = ratio_minus_one({1.5, NAN}, {1.0, 0.1});
  CHECK(e.mean == Approx(0.5));
  CHECK(std::isnan(e.error));
}

// ---- names -------------------------------------------------------------------------------------

TEST_CASE("regime and boundary kind names are the words written in the tables", "[classification]") {
  CHECK(to_string(Regime::inertial) == "inertial");
  CHECK(to_string(Regime::elastic_inertial) == "elastic-inertial");
  CHECK(to_string(Regime::elastic_quasistatic) == "elastic-quasistatic");
  CHECK(to_string(Regime::hard_model_fails) == "hard-model-fails");
  CHECK(to_string(Regime::no_data) == "no-data");
  CHECK(to_string(Boundary::Kind::crossed) == "crossed");
  CHECK(to_string(Boundary::Kind::inertial_everywhere) == "inertial-everywhere");
  CHECK(to_string(Boundary::Kind::never_inertial) == "never-inertial");
  CHECK(to_string(Boundary::Kind::undefined) == "undefined");
}

// ---- deltas ------------------------------------------------------------------------------------

TEST_CASE("delta is the larger of delta_tau and delta_p in magnitude with its own error", "[classification]") {
  const HardReference hard = hard_ok(2.0, 4.0);
  std::vector<SoftPoint> points{
      // delta_tau = 0.1, delta_p = -0.3: p decides (negative, larger in magnitude)
      soft(10.0, {2.2, 0.0}, {2.8, 0.4}, {0.22, 0.0}),
      // delta_tau = -0.2 (error 0.05), delta_p = 0.05: tau decides
      soft(100.0, {1.6, 0.1}, {4.2, 0.0}, {0.016, 0.0}),
  };
  const auto c = classify_series(points, hard, {});
  REQUIRE(c.size() == 2);
  CHECK(c[0].delta_tau.mean == Approx(0.1).epsilon(1e-12));
  CHECK(c[0].delta_p.mean == Approx(-0.3).epsilon(1e-12));
  CHECK(c[0].delta.mean == Approx(-0.3).epsilon(1e-12));
  CHECK(c[0].delta.error == Approx(0.7 * 0.4 / 2.8).epsilon(1e-12));
  CHECK(contains(c[0].reason, "delta_p"));
  CHECK(c[1].delta.mean == Approx(-0.2).epsilon(1e-12));
  CHECK(c[1].delta.error == Approx(0.8 * 0.1 / 1.6).epsilon(1e-12));
  CHECK(contains(c[1].reason, "delta_tau"));
}

TEST_CASE("a NaN delta_p leaves delta to delta_tau", "[classification]") {
  std::vector<SoftPoint> points{soft(10.0, {1.02, 0.0}, {NAN, NAN}, {0.1, 0.0}),
                                soft(20.0, {1.3, 0.0}, {NAN, NAN}, {0.05, 0.0})};
  const auto c = classify_series(points, hard_ok(), {});
  CHECK(std::isnan(c[0].delta_p.mean));
  CHECK(c[0].delta.mean == Approx(0.02));
  CHECK(c[0].regime == Regime::inertial);
  CHECK(c[1].delta.mean == Approx(0.3));
  CHECK(c[1].regime == Regime::elastic_inertial);
}

// ---- labels ------------------------------------------------------------------------------------

TEST_CASE("every label from one series against an ok hard reference", "[classification]") {
  std::vector<SoftPoint> points{
      soft(1.0, {5.0, 0.1}, {1.0, 0.0}, {2.0, 0.02}, 0.9),   // flat: quasi-static
      soft(10.0, {5.0, 0.1}, {1.0, 0.0}, {2.0, 0.02}, 0.9),  // flat towards 100 too: quasi-static
      soft(100.0, {1.5, 0.01}, {1.0, 0.0}, {1.9, 0.0}, 0.2), // steep towards 1000, few enduring contacts
      soft(1000.0, {1.2, 0.01}, {1.0, 0.0}, {0.0012, 0.0}, 0.1),
      soft(1e4, {1.01, 0.01}, {1.0, 0.0}, {1.01e-4, 0.0}, 0.0),
      soft(1e5, {1.0, 0.01}, {1.0, 0.0}, {1e-5, 0.0}, 0.0),
  };
  points.push_back(soft(1e6, {NAN, NAN}, {NAN, NAN}, {NAN, NAN}));
  points.back().ok = false;
  const auto c = classify_series(points, hard_ok(), {});
  REQUIRE(c.size() == 7);
  CHECK(c[0].regime == Regime::elastic_quasistatic);
  CHECK(c[1].regime == Regime::elastic_quasistatic);
  CHECK(c[2].regime == Regime::elastic_inertial);
  CHECK(c[3].regime == Regime::elastic_inertial);
  CHECK(c[4].regime == Regime::inertial);
  CHECK(c[5].regime == Regime::inertial);
  CHECK(c[6].regime == Regime::no_data);
  CHECK(std::isnan(c[6].delta.mean));
  CHECK(std::isnan(c[6].slope.mean));
  // The reasons carry the deciding numbers.
  CHECK(contains(c[0].reason, "enduring contacts"));
  CHECK(contains(c[0].reason, "0.9"));
  CHECK(contains(c[0].reason, "> -0.25"));
  CHECK(contains(c[2].reason, "0.5"));
  CHECK(contains(c[2].reason, "outside tolerance 0.05"));
  CHECK(contains(c[4].reason, "|delta_tau| = 0.01 +- 0.01 within tolerance 0.05"));
  CHECK(contains(c[6].reason, "did not finish"));
}

TEST_CASE("hard_model_fails names the hard state and leaves the deltas NaN", "[classification]") {
  std::vector<SoftPoint> points{soft_inertial(100.0, 1.0), soft_inertial(1000.0, 1.0)};
  const auto c = classify_series(points, hard_failed("collapsed"), {});
  for (const auto& p : c) {
    CHECK(p.regime == Regime::hard_model_fails);
    CHECK(contains(p.reason, "collapsed"));
    CHECK(std::isnan(p.delta_tau.mean));
    CHECK(std::isnan(p.delta_p.mean));
    CHECK(std::isnan(p.delta.mean));
    CHECK(p.slope.mean == Approx(-1.0).margin(1e-12)); // the slope does not need the hard reference
  }
}

TEST_CASE("quasi-static beats hard failure but only with enough enduring stress", "[classification]") {
  std::vector<SoftPoint> points{soft(10.0, {9.0, 0.1}, {9.0, 0.1}, {0.9, 0.01}, 0.8),
                                soft(100.0, {90.0, 1.0}, {90.0, 1.0}, {0.9, 0.01}, 0.8)};
  const auto jammed = classify_series(points, hard_failed("failed: jammed"), {});
  CHECK(jammed[0].regime == Regime::elastic_quasistatic);
  CHECK(jammed[1].regime == Regime::elastic_quasistatic);

  for (auto& p : points) p.enduring_stress_fraction = 0.3;
  const auto loose = classify_series(points, hard_failed("failed: jammed"), {});
  CHECK(loose[0].regime == Regime::hard_model_fails);
  CHECK(contains(loose[0].reason, "failed: jammed"));
}

TEST_CASE("quasi-static beats an inertial-looking delta", "[classification]") {
  // delta = 0 but the elastic stress is flat and carried by enduring contacts.
  std::vector<SoftPoint> points{soft(10.0, {1.0, 0.0}, {1.0, 0.0}, {0.1, 0.0}, 0.7),
                                soft(20.0, {1.0, 0.0}, {1.0, 0.0}, {0.1, 0.0}, 0.7)};
  const auto c = classify_series(points, hard_ok(), {});
  CHECK(c[0].regime == Regime::elastic_quasistatic);
  CHECK(c[1].regime == Regime::elastic_quasistatic);
}

TEST_CASE("no_data comes first even for a point that looks quasi-static", "[classification]") {
  std::vector<SoftPoint> points{soft(10.0, {1.0, 0.0}, {1.0, 0.0}, {0.1, 0.0}, 0.9),
                                soft(20.0, {1.0, 0.0}, {1.0, 0.0}, {0.1, 0.0}, 0.9),
                                soft(40.0, {1.0, 0.0}, {1.0, 0.0}, {0.1, 0.0}, 0.9)};
  points[1].ok = false;
  for (const auto& hard : {hard_ok(), hard_failed("collapsed")}) {
    const auto c = classify_series(points, hard, {});
    CHECK(c[0].regime == Regime::elastic_quasistatic);
    CHECK(c[1].regime == Regime::no_data);
    CHECK(std::isnan(c[1].delta.mean)); // a failed soft case never gives a delta
    CHECK(c[2].regime == Regime::elastic_quasistatic);
  }
}

TEST_CASE("quasi-static thresholds: slope strictly above and enduring fraction at least", "[classification]") {
  ClassificationRules rules;
  rules.quasistatic_slope = -0.25;
  rules.persistent_stress_fraction = 0.5;
  const auto series = [&](double slope, double enduring) {
    std::vector<SoftPoint> points;
    for (const double k : {10.0, 100.0})
      points.push_back(soft(k, {1.5, 0.0}, {1.5, 0.0}, {std::pow(k, slope), 0.0}, enduring));
    return classify_series(points, hard_ok(), rules);
  };
  CHECK(series(-0.24, 0.5)[0].regime == Regime::elastic_quasistatic); // fraction exactly at the threshold
  CHECK(series(-0.24, 0.49)[0].regime == Regime::elastic_inertial);
  CHECK(series(-0.26, 0.9)[0].regime == Regime::elastic_inertial);
  CHECK(series(-0.5, 1.0)[1].regime == Regime::elastic_inertial); // Campbell's elastic-inertial slope
  CHECK(series(0.1, 0.6)[1].regime == Regime::elastic_quasistatic);
  CHECK(series(-0.24, NAN)[0].regime == Regime::elastic_inertial); // unknown fraction never persists
  // A flat series has slope exactly 0: at a threshold of 0 it is not strictly above.
  rules.quasistatic_slope = 0.0;
  CHECK(series(0.0, 1.0)[0].slope.mean == 0.0);
  CHECK(series(0.0, 1.0)[0].regime == Regime::elastic_inertial);
  CHECK(series(0.01, 1.0)[0].regime == Regime::elastic_quasistatic);
}

TEST_CASE("a soft point with no finite delta against an ok hard reference is no_data", "[classification]") {
  std::vector<SoftPoint> points{soft(10.0, {NAN, NAN}, {NAN, NAN}, {0.1, 0.0}),
                                soft(100.0, {1.0, 0.0}, {1.0, 0.0}, {0.01, 0.0})};
  const auto c = classify_series(points, hard_ok(), {});
  CHECK(c[0].regime == Regime::no_data);
  CHECK(contains(c[0].reason, "no finite delta"));
  CHECK(c[1].regime == Regime::inertial);
  // A zero hard stress gives no ratio either.
  const auto zero = classify_series(points, hard_ok(0.0, 0.0), {});
  CHECK(zero[1].regime == Regime::no_data);
}

// ---- tolerance and error multiplier ------------------------------------------------------------

TEST_CASE("a point is labelled by its central delta, the error multiplier only noted", "[classification]") {
  // delta = 0.07 +- 0.03 against tolerance 0.05: outside by the mean, inside within one error. The label
  // follows the mean, as the boundary's kind and kstar_c do, so that the two never contradict.
  const std::vector<SoftPoint> points{soft_inertial(100.0, 1.07, 0.03), soft_inertial(1000.0, 1.04, 0.03)};
  for (const double m : {0.0, 0.5, 1.0, 3.0}) {
    const auto c = classify_series(points, hard_ok(), rules_with(0.05, m));
    CHECK(c[0].delta.mean == Approx(0.07));
    CHECK(c[0].delta.error == Approx(0.03));
    CHECK(c[0].regime == Regime::elastic_inertial);
    CHECK(c[1].regime == Regime::inertial);
  }
  // The reason says where m error bars reach across the tolerance: 0.07 - 0.03 <= 0.05, 0.04 + 0.03 > 0.05.
  const auto m1 = classify_series(points, hard_ok(), rules_with(0.05, 1.0));
  CHECK(contains(m1[0].reason, "outside tolerance 0.05, but within 1 errors of it"));
  CHECK(contains(m1[1].reason, "within tolerance 0.05, not by 1 errors"));
  // 0.07 - 0.5 * 0.03 = 0.055 > 0.05 and 0.04 + 0.5 * 0.03 = 0.055 > 0.05; with m = 0 never.
  const auto half = classify_series(points, hard_ok(), rules_with(0.05, 0.5));
  CHECK_FALSE(contains(half[0].reason, "errors"));
  CHECK(contains(half[1].reason, "not by 0.5 errors"));
  const auto m0 = classify_series(points, hard_ok(), rules_with(0.05, 0.0));
  CHECK_FALSE(contains(m0[0].reason, "errors"));
  CHECK_FALSE(contains(m0[1].reason, "errors"));
  // A looser tolerance takes it in.
  CHECK(classify_series(points, hard_ok(), rules_with(0.08, 0.0))[0].regime == Regime::inertial);
}

TEST_CASE("labels and the boundary agree: every point at or above kstar_c is inertial", "[classification][boundary]") {
  // Random monotone-ish series with error bars: where the boundary is crossed, points above kstar_c are
  // inertial and the one just below it is not; never-inertial means the top point is not inertial;
  // inertial-everywhere means every point is.
  std::uint64_t state = 12345;
  const auto uniform = [&state] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) * 0x1.0p-53;
  };
  for (int trial = 0; trial < 500; ++trial) {
    std::vector<SoftPoint> points;
    double level = 0.3 * uniform();
    for (int k = 0; k < 5; ++k) {
      points.push_back(soft_inertial(std::pow(10.0, k + 2), 1.0 + level + 0.03 * (uniform() - 0.5), 0.04 * uniform()));
      level *= 0.3 + 0.5 * uniform();
    }
    const auto rules = rules_with(0.05, 1.0);
    const auto c = classify_series(points, hard_ok(), rules);
    const Boundary b = find_boundary(c, rules);
    INFO("trial " << trial);
    if (b.kind == Boundary::Kind::inertial_everywhere)
      for (const auto& p : c) CHECK(p.regime == Regime::inertial);
    if (b.kind == Boundary::Kind::never_inertial) CHECK(c.back().regime != Regime::inertial);
    if (b.kind == Boundary::Kind::crossed) {
      for (const auto& p : c)
        if (p.kstar >= b.kstar_c) CHECK(p.regime == Regime::inertial);
      std::size_t first_above = 0;
      while (c[first_above].kstar < b.kstar_c) ++first_above;
      REQUIRE(first_above > 0);
      CHECK(c[first_above - 1].regime != Regime::inertial);
    }
  }
}

TEST_CASE("a delta exactly at the tolerance is inertial", "[classification]") {
  // 1.5 / 1 - 1 = 0.5 exactly in binary.
  const std::vector<SoftPoint> points{soft_inertial(100.0, 1.5, 0.0), soft_inertial(1000.0, 1.5000001, 0.0)};
  const auto c = classify_series(points, hard_ok(), rules_with(0.5, 1.0));
  CHECK(c[0].delta.mean == 0.5);
  CHECK(c[0].regime == Regime::inertial);
  CHECK(c[1].regime == Regime::elastic_inertial);
}

TEST_CASE("a NaN delta error counts as zero in the reason's error bars", "[classification]") {
  const std::vector<SoftPoint> points{soft_inertial(100.0, 1.07, NAN), soft_inertial(1000.0, 1.04, NAN)};
  const auto c = classify_series(points, hard_ok(), rules_with(0.05, 3.0));
  CHECK(std::isnan(c[0].delta.error));
  CHECK(c[0].regime == Regime::elastic_inertial);
  CHECK(c[1].regime == Regime::inertial);
  CHECK_FALSE(contains(c[0].reason, "errors"));
  CHECK_FALSE(contains(c[1].reason, "errors"));
}

TEST_CASE("a negative delta is judged by its magnitude", "[classification]") {
  const std::vector<SoftPoint> points{soft_inertial(100.0, 0.9, 0.0), soft_inertial(1000.0, 0.97, 0.0)};
  const auto c = classify_series(points, hard_ok(), {});
  CHECK(c[0].regime == Regime::elastic_inertial);
  CHECK(c[1].regime == Regime::inertial);
}

// ---- slopes ------------------------------------------------------------------------------------

TEST_CASE("slopes of exact power laws are exact at inner and end points", "[classification]") {
  // Unevenly spaced k*: central differences of a power law are still exact in ln-ln.
  const std::vector<double> kstar{10.0, 30.0, 100.0, 1000.0, 2.5e4};
  for (const double s : {-1.0, -0.5, 0.0}) {
    std::vector<SoftPoint> points;
    points.reserve(kstar.size());
    for (const double k : kstar) points.push_back(soft(k, {1.0, 0.0}, {1.0, 0.0}, {3.7 * std::pow(k, s), 0.0}));
    const auto c = classify_series(points, hard_ok(), {});
    REQUIRE(c.size() == kstar.size());
    for (const auto& p : c) {
      CHECK(p.slope.mean == Approx(s).margin(1e-12));
      CHECK(p.slope.error == 0.0);
    }
  }
}

TEST_CASE("slope errors from the relative errors of the two neighbours", "[classification]") {
  // tau d/K = k*^-1/2 with 2 % and 4 % and 3 % errors.
  const auto elastic = [](double k, double relative_error) {
    return soft(k, {1.0, 0.0}, {1.0, 0.0}, {std::pow(k, -0.5), relative_error * std::pow(k, -0.5)});
  };
  std::vector<SoftPoint> points{elastic(10.0, 0.02), elastic(100.0, 0.04), elastic(1000.0, 0.03)};
  const auto c = classify_series(points, hard_ok(), {});
  const double ln10 = std::log(10.0);
  // Ends: one-sided between neighbours a and b one decade apart.
  CHECK(c[0].slope.error == Approx(std::sqrt(0.02 * 0.02 + 0.04 * 0.04) / ln10).epsilon(1e-12));
  CHECK(c[2].slope.error == Approx(std::sqrt(0.04 * 0.04 + 0.03 * 0.03) / ln10).epsilon(1e-12));
  // Inner: the outer two, two decades apart; its own error does not enter.
  CHECK(c[1].slope.error == Approx(std::sqrt(0.02 * 0.02 + 0.03 * 0.03) / (2 * ln10)).epsilon(1e-12));
  for (const auto& p : c) CHECK(p.slope.mean == Approx(-0.5).margin(1e-12));
}

TEST_CASE("slopes skip points that are not ok", "[classification]") {
  std::vector<SoftPoint> points;
  for (const double k : {10.0, 100.0, 1000.0, 1e4}) points.push_back(soft(k, {1.0, 0.0}, {1.0, 0.0}, {2.0 / k, 0.0}));
  points[1].ok = false;
  points[1].tau_elastic = {50.0, 0.0}; // garbage that would spoil the neighbours' slopes if used
  const auto c = classify_series(points, hard_ok(), {});
  CHECK(std::isnan(c[1].slope.mean));
  CHECK(c[0].slope.mean == Approx(-1.0).margin(1e-12));
  CHECK(c[2].slope.mean == Approx(-1.0).margin(1e-12));
  CHECK(c[3].slope.mean == Approx(-1.0).margin(1e-12));
}

TEST_CASE("slopes are NaN with fewer than two ok points or a non-positive elastic stress", "[classification]") {
  SECTION("one point") {
    const auto c = classify_series({soft(10.0, {1.0, 0.0}, {1.0, 0.0}, {0.1, 0.0}, 1.0)}, hard_ok(), {});
    CHECK(std::isnan(c[0].slope.mean));
    CHECK(c[0].regime == Regime::inertial); // no slope: the quasi-static rule cannot fire
  }
  SECTION("two points one not ok") {
    std::vector<SoftPoint> points{soft(10.0, {1.0, 0.0}, {1.0, 0.0}, {0.1, 0.0}),
                                  soft(100.0, {1.0, 0.0}, {1.0, 0.0}, {0.01, 0.0})};
    points[0].ok = false;
    const auto c = classify_series(points, hard_ok(), {});
    CHECK(std::isnan(c[0].slope.mean));
    CHECK(std::isnan(c[1].slope.mean));
  }
  SECTION("a zero elastic stress") {
    std::vector<SoftPoint> points;
    for (const double k : {10.0, 100.0, 1000.0, 1e4}) points.push_back(soft(k, {1.0, 0.0}, {1.0, 0.0}, {1.0 / k, 0.0}));
    points[0].tau_elastic = {0.0, 0.0};
    const auto c = classify_series(points, hard_ok(), {});
    CHECK(std::isnan(c[0].slope.mean)); // uses points 0 and 1
    CHECK(std::isnan(c[1].slope.mean)); // uses points 0 and 2
    CHECK(c[2].slope.mean == Approx(-1.0).margin(1e-12));
    CHECK(c[3].slope.mean == Approx(-1.0).margin(1e-12));
  }
  SECTION("a negative elastic stress") {
    std::vector<SoftPoint> points{soft(10.0, {1.0, 0.0}, {1.0, 0.0}, {-0.1, 0.0}),
                                  soft(100.0, {1.0, 0.0}, {1.0, 0.0}, {0.01, 0.0})};
    const auto c = classify_series(points, hard_ok(), {});
    CHECK(std::isnan(c[0].slope.mean));
    CHECK(std::isnan(c[1].slope.mean));
  }
}

// ---- order -------------------------------------------------------------------------------------

TEST_CASE("unsorted input comes back sorted by kstar with each point's own numbers", "[classification]") {
  std::vector<SoftPoint> points;
  for (const double k : {1000.0, 10.0, 1e4, 100.0})
    points.push_back(soft(k, {1.0 + 1.0 / k, 0.0}, {1.0, 0.0}, {5.0 / std::sqrt(k), 0.0}));
  const auto c = classify_series(points, hard_ok(), {});
  REQUIRE(c.size() == 4);
  CHECK(c[0].kstar == 10.0);
  CHECK(c[1].kstar == 100.0);
  CHECK(c[2].kstar == 1000.0);
  CHECK(c[3].kstar == 1e4);
  for (const auto& p : c) {
    CHECK(p.delta_tau.mean == Approx(1.0 / p.kstar).epsilon(1e-9));
    CHECK(p.slope.mean == Approx(-0.5).margin(1e-12)); // neighbours taken after sorting
  }
  CHECK(c[0].regime == Regime::elastic_inertial); // delta 0.1
  CHECK(c[1].regime == Regime::inertial);         // delta 0.01
}

// ---- boundary ----------------------------------------------------------------------------------

TEST_CASE("boundary is undefined without any finite delta", "[classification][boundary]") {
  CHECK(find_boundary({}, {}).kind == Boundary::Kind::undefined);
  const std::vector<SoftPoint> points{soft_inertial(10.0, 1.5), soft_inertial(100.0, 1.0)};
  const auto b = find_boundary(classify_series(points, hard_failed("collapsed"), {}), {});
  CHECK(b.kind == Boundary::Kind::undefined);
  CHECK(std::isnan(b.kstar_c));
  CHECK(std::isnan(b.kstar_c_low));
  CHECK(std::isnan(b.kstar_c_high));
}

TEST_CASE("boundary crossing interpolated in ln kstar matches the hand-computed value", "[classification][boundary]") {
  // w = 0.2 0.08 0.02 at 10 100 1000 with tolerance 0.05: the top point is within, 100 is not.
  // ln k_c = ln 100 + (0.08 - 0.05) / (0.08 - 0.02) (ln 1000 - ln 100): k_c = 100 sqrt(10).
  const std::vector<ClassifiedPoint> series{with_delta(10.0, 0.2, 0.01), with_delta(100.0, -0.08, 0.01),
                                            with_delta(1000.0, 0.02, 0.01)};
  const auto b = find_boundary(series, rules_with(0.05, 1.0));
  CHECK(b.kind == Boundary::Kind::crossed);
  CHECK(b.kstar_c == Approx(100.0 * std::sqrt(10.0)).epsilon(1e-12));
  // Lower curve 0.19 0.07 0.01: fraction 0.02 / 0.06. Upper 0.21 0.09 0.03: fraction 0.04 / 0.06.
  CHECK(b.kstar_c_low == Approx(100.0 * std::pow(10.0, 1.0 / 3.0)).epsilon(1e-12));
  CHECK(b.kstar_c_high == Approx(100.0 * std::pow(10.0, 2.0 / 3.0)).epsilon(1e-12));
  CHECK(b.kstar_c_low < b.kstar_c);
  CHECK(b.kstar_c < b.kstar_c_high);
  // Without the multiplier all three coincide.
  const auto b0 = find_boundary(series, rules_with(0.05, 0.0));
  CHECK(b0.kstar_c_low == Approx(b0.kstar_c).epsilon(1e-12));
  CHECK(b0.kstar_c_high == Approx(b0.kstar_c).epsilon(1e-12));
}

TEST_CASE("boundary of a non-monotone curve is the highest crossing", "[classification][boundary]") {
  // Within at 1e5 and 1e3 and 10: scanning down from the top, the first point outside is 1e4.
  const std::vector<ClassifiedPoint> series{with_delta(10.0, 0.01), with_delta(100.0, 0.2), with_delta(1000.0, 0.02),
                                            with_delta(1e4, 0.1), with_delta(1e5, 0.01)};
  const auto b = find_boundary(series, rules_with(0.05, 1.0));
  CHECK(b.kind == Boundary::Kind::crossed);
  CHECK(b.kstar_c == Approx(std::pow(10.0, 4.0 + 5.0 / 9.0)).epsilon(1e-12));
}

TEST_CASE("boundary is never-inertial when the largest kstar is outside", "[classification][boundary]") {
  SECTION("none within") {
    const std::vector<ClassifiedPoint> series{with_delta(10.0, 0.3), with_delta(100.0, 0.2), with_delta(1000.0, 0.1)};
    const auto b = find_boundary(series, rules_with(0.05, 0.0));
    CHECK(b.kind == Boundary::Kind::never_inertial);
    CHECK(std::isnan(b.kstar_c));
    CHECK(b.kstar_c_low == 1000.0); // the boundary lies above the sweep
    CHECK(std::isnan(b.kstar_c_high));
  }
  SECTION("within lower down only") {
    const std::vector<ClassifiedPoint> series{with_delta(10.0, 0.01), with_delta(100.0, 0.2)};
    const auto b = find_boundary(series, rules_with(0.05, 0.0));
    CHECK(b.kind == Boundary::Kind::never_inertial);
    CHECK(std::isnan(b.kstar_c));
    CHECK(b.kstar_c_low == 100.0);
    CHECK(std::isnan(b.kstar_c_high));
  }
  SECTION("the lower curve crosses") {
    // w = 0.2 0.07 err 0.03: lower 0.17 0.04 crosses at fraction 0.12 / 0.13.
    const std::vector<ClassifiedPoint> series{with_delta(10.0, 0.2, 0.03), with_delta(100.0, 0.07, 0.03)};
    const auto b = find_boundary(series, rules_with(0.05, 1.0));
    CHECK(b.kind == Boundary::Kind::never_inertial);
    CHECK(b.kstar_c_low == Approx(10.0 * std::pow(10.0, 12.0 / 13.0)).epsilon(1e-12));
    CHECK(std::isnan(b.kstar_c_high));
  }
}

TEST_CASE("boundary is inertial-everywhere when every point is within", "[classification][boundary]") {
  SECTION("upper curve also within") {
    const std::vector<ClassifiedPoint> series{with_delta(1000.0, 0.01, 0.01), with_delta(10.0, 0.04, 0.005)};
    const auto b = find_boundary(series, rules_with(0.05, 1.0));
    CHECK(b.kind == Boundary::Kind::inertial_everywhere);
    CHECK(std::isnan(b.kstar_c));
    CHECK(std::isnan(b.kstar_c_low));
    CHECK(b.kstar_c_high == 10.0); // the boundary lies below the sweep
  }
  SECTION("upper curve crosses") {
    // w = 0.04 0.01 err 0.03: upper 0.07 0.04 crosses at fraction 0.02 / 0.03.
    const std::vector<ClassifiedPoint> series{with_delta(10.0, 0.04, 0.03), with_delta(100.0, 0.01, 0.03)};
    const auto b = find_boundary(series, rules_with(0.05, 1.0));
    CHECK(b.kind == Boundary::Kind::inertial_everywhere);
    CHECK(std::isnan(b.kstar_c));
    CHECK(std::isnan(b.kstar_c_low));
    CHECK(b.kstar_c_high == Approx(10.0 * std::pow(10.0, 2.0 / 3.0)).epsilon(1e-12));
  }
}

TEST_CASE("boundary bounds are NaN when a shifted curve leaves the sweep", "[classification][boundary]") {
  // w = 0.08 0.02 err 0.04: lower 0.04 0 is within everywhere (no lower bound), upper 0.12 0.06 is
  // never within (no upper bound); the central curve crosses at 10 sqrt(10).
  const std::vector<ClassifiedPoint> series{with_delta(10.0, 0.08, 0.04), with_delta(100.0, 0.02, 0.04)};
  const auto b = find_boundary(series, rules_with(0.05, 1.0));
  CHECK(b.kind == Boundary::Kind::crossed);
  CHECK(b.kstar_c == Approx(10.0 * std::sqrt(10.0)).epsilon(1e-12));
  CHECK(std::isnan(b.kstar_c_low));
  CHECK(std::isnan(b.kstar_c_high));
}

TEST_CASE("boundary lower curve is clamped at zero", "[classification][boundary]") {
  // w = 0.1 0.01 err 0 0.05: lower curve 0.1 max(-0.04 0) = 0 crosses at fraction 0.05 / 0.1 = 1/2
  // (unclamped it would be 0.05 / 0.14).
  const std::vector<ClassifiedPoint> series{with_delta(10.0, 0.1, 0.0), with_delta(100.0, 0.01, 0.05)};
  const auto b = find_boundary(series, rules_with(0.05, 1.0));
  CHECK(b.kstar_c_low == Approx(10.0 * std::sqrt(10.0)).epsilon(1e-12));
  CHECK(b.kstar_c == Approx(10.0 * std::pow(10.0, 0.05 / 0.09)).epsilon(1e-12));
}

TEST_CASE("boundary ignores NaN deltas and order and counts NaN errors as zero", "[classification][boundary]") {
  const std::vector<ClassifiedPoint> sorted{with_delta(10.0, 0.2, NAN), with_delta(100.0, 0.08, NAN),
                                            with_delta(1000.0, 0.02, NAN)};
  std::vector<ClassifiedPoint> shuffled{sorted[2], with_delta(300.0, NAN, NAN), sorted[0], sorted[1],
                                        with_delta(5000.0, NAN, 0.01)};
  for (const auto& series : {sorted, shuffled}) {
    const auto b = find_boundary(series, rules_with(0.05, 2.0));
    CHECK(b.kind == Boundary::Kind::crossed);
    CHECK(b.kstar_c == Approx(100.0 * std::sqrt(10.0)).epsilon(1e-12));
    CHECK(b.kstar_c_low == Approx(b.kstar_c).epsilon(1e-12));
    CHECK(b.kstar_c_high == Approx(b.kstar_c).epsilon(1e-12));
  }
}

TEST_CASE("boundary exactly at a point is that point", "[classification][boundary]") {
  const std::vector<ClassifiedPoint> series{with_delta(10.0, 0.2), with_delta(100.0, 0.05), with_delta(1000.0, 0.0)};
  const auto b = find_boundary(series, rules_with(0.05, 0.0));
  CHECK(b.kind == Boundary::Kind::crossed);
  CHECK(b.kstar_c == Approx(100.0).epsilon(1e-12));
}

TEST_CASE("boundary counts a point exactly at the tolerance as within", "[classification][boundary]") {
  const std::vector<ClassifiedPoint> series{with_delta(10.0, 0.5), with_delta(100.0, 0.25)};
  const auto b = find_boundary(series, rules_with(0.5, 0.0));
  CHECK(b.kind == Boundary::Kind::inertial_everywhere);
  CHECK(b.kstar_c_high == 10.0);
  const auto above = find_boundary({with_delta(10.0, 0.5000001), with_delta(100.0, 0.25)}, rules_with(0.5, 0.0));
  CHECK(above.kind == Boundary::Kind::crossed);
}

TEST_CASE("boundary bounds are ordered on random series", "[classification][boundary]") {
  test::TestRandom rng(31);
  int crossed = 0, bounded = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<ClassifiedPoint> series;
    const int n = 2 + static_cast<int>(rng.uniform() * 6);
    series.reserve(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i)
      series.push_back(
          with_delta(std::pow(10.0, rng.uniform(0.0, 6.0)), rng.uniform(-0.2, 0.2), rng.uniform(0.0, 0.05)));
    const auto b = find_boundary(series, rules_with(0.05, rng.uniform(0.0, 2.0)));
    double lo = INFINITY, hi = 0.0;
    for (const auto& p : series) {
      lo = std::min(lo, p.kstar);
      hi = std::max(hi, p.kstar);
    }
    if (b.kind == Boundary::Kind::crossed) {
      ++crossed;
      CHECK(b.kstar_c >= lo);
      CHECK(b.kstar_c <= hi);
      if (!std::isnan(b.kstar_c_low)) CHECK(b.kstar_c_low <= b.kstar_c * (1 + 1e-12));
      if (!std::isnan(b.kstar_c_high)) CHECK(b.kstar_c_high >= b.kstar_c * (1 - 1e-12));
    }
    if (!std::isnan(b.kstar_c_low) && !std::isnan(b.kstar_c_high)) {
      ++bounded;
      CHECK(b.kstar_c_low <= b.kstar_c_high * (1 + 1e-12));
    }
    if (!std::isnan(b.kstar_c_low)) CHECK((b.kstar_c_low >= lo && b.kstar_c_low <= hi));
    if (!std::isnan(b.kstar_c_high)) CHECK((b.kstar_c_high >= lo && b.kstar_c_high <= hi));
  }
  // The test means something only if many series cross and keep both bounds.
  CHECK(crossed > 200);
  CHECK(bounded > 200);
}

TEST_CASE("boundary from classified soft points end to end", "[classification][boundary]") {
  // delta_tau = 1 / k*^(1/2): 0.316 0.1 0.0316 0.01 at k* = 10 100 1000 1e4.
  std::vector<SoftPoint> points;
  for (const double k : {1e4, 10.0, 1000.0, 100.0}) points.push_back(soft_inertial(k, 1.0 + 1.0 / std::sqrt(k)));
  const auto c = classify_series(points, hard_ok(), {});
  const auto b = find_boundary(c, {});
  CHECK(b.kind == Boundary::Kind::crossed);
  // Between 100 (0.1) and 1000 (0.0316): fraction (0.1 - 0.05) / (0.1 - 0.0316...).
  const double w1 = 0.1, w2 = 1.0 / std::sqrt(1000.0);
  CHECK(b.kstar_c == Approx(100.0 * std::pow(10.0, (w1 - 0.05) / (w1 - w2))).epsilon(1e-9));
  CHECK(at(c, 100.0).regime == Regime::elastic_inertial);
  CHECK(at(c, 1000.0).regime == Regime::inertial);
}

// ---- validation --------------------------------------------------------------------------------

TEST_CASE("validate accepts the defaults and the closed ends", "[classification][validate]") {
  CHECK_NOTHROW(validate(ClassificationRules{}));
  ClassificationRules r;
  r.tolerance = 0.999;
  r.error_multiplier = 0.0;
  r.quasistatic_slope = -0.999;
  r.persistent_stress_fraction = 0.0;
  CHECK_NOTHROW(validate(r));
  r.persistent_stress_fraction = 1.0;
  r.quasistatic_slope = 0.499;
  CHECK_NOTHROW(validate(r));
}

TEST_CASE("validate names the study field that is out of range", "[classification][validate]") {
  const auto bad = [](auto set, const char* field) {
    ClassificationRules r;
    set(r);
    CHECK_THROWS_AS(validate(r), InputError);
    CHECK_THROWS_WITH(validate(r), Catch::Contains(field));
  };
  bad([](auto& r) { r.tolerance = 0.0; }, "study.tolerance");
  bad([](auto& r) { r.tolerance = 1.0; }, "study.tolerance");
  bad([](auto& r) { r.tolerance = NAN; }, "study.tolerance");
  bad([](auto& r) { r.error_multiplier = -0.1; }, "study.error_multiplier");
  bad([](auto& r) { r.error_multiplier = INFINITY; }, "study.error_multiplier");
  bad([](auto& r) { r.quasistatic_slope = -1.0; }, "study.quasistatic_slope");
  bad([](auto& r) { r.quasistatic_slope = 0.5; }, "study.quasistatic_slope");
  bad([](auto& r) { r.persistent_stress_fraction = -0.01; }, "study.persistent_stress_fraction");
  bad([](auto& r) { r.persistent_stress_fraction = 1.01; }, "study.persistent_stress_fraction");
  // The message also carries the value and the range, so a study file can be fixed from it alone.
  ClassificationRules r;
  r.tolerance = 1.5;
  CHECK_THROWS_WITH(validate(r), Catch::Contains("1.5") && Catch::Contains("(0, 1)"));
}
