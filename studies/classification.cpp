#include "studies/classification.hpp"

#include <algorithm>
#include <cstddef>
#include <span>

#include <fmt/format.h>

#include "common/errors.hpp"

namespace bagnold::studies {

namespace {

// Three significant digits are enough for a reason a person reads; the tables carry full values.
std::string num(double x) { return fmt::format("{:.3g}", x); }

// A NaN k* (a point whose sweep value is unknown) sorts last instead of breaking the ordering.
bool kstar_less(double a, double b) { return !std::isnan(a) && (std::isnan(b) || a < b); }

// An unknown error neither widens nor narrows the tolerance: it counts as zero.
double known_error(const Measured& m) { return std::isnan(m.error) ? 0.0 : m.error; }

// The larger of the two deltas in magnitude; a NaN one never wins over a finite one, and a tie
// goes to tau (the quantity the map is about).
struct Chosen {
  Measured delta;
  const char* name;
};
Chosen larger_delta(const Measured& delta_tau, const Measured& delta_p) {
  if (std::isnan(delta_tau.mean)) return {delta_p, "delta_p"};
  if (std::isnan(delta_p.mean)) return {delta_tau, "delta_tau"};
  if (std::abs(delta_p.mean) > std::abs(delta_tau.mean)) return {delta_p, "delta_p"};
  return {delta_tau, "delta_tau"};
}

// d ln(tau d/K) / d ln k* from two points a and b (one of them may be the point itself at the
// ends of the series).
Measured log_slope(const SoftPoint& a, const SoftPoint& b) {
  const double ta = a.tau_elastic.mean, tb = b.tau_elastic.mean;
  if (!(ta > 0.0) || !(tb > 0.0) || !(a.kstar > 0.0) || !(b.kstar > 0.0)) return {};
  const double dlnk = std::log(b.kstar) - std::log(a.kstar);
  if (!(dlnk != 0.0) || !std::isfinite(dlnk)) return {}; // repeated k*: no slope to speak of
  const double ra = a.tau_elastic.error / ta, rb = b.tau_elastic.error / tb;
  return {(std::log(tb) - std::log(ta)) / dlnk, std::sqrt(ra * ra + rb * rb) / std::abs(dlnk)};
}

// Central differences among the ok points (a failed case says nothing about the trend); NaN for
// points that are not ok and for every point of a series with fewer than two ok points.
std::vector<Measured> slopes(std::span<const SoftPoint> points) {
  std::vector<std::size_t> ok;
  for (std::size_t j = 0; j < points.size(); ++j)
    if (points[j].ok) ok.push_back(j);
  std::vector<Measured> result(points.size());
  if (ok.size() < 2) return result;
  for (std::size_t i = 0; i < ok.size(); ++i) {
    const std::size_t a = i == 0 ? i : i - 1;
    const std::size_t b = i + 1 == ok.size() ? i : i + 1;
    result[ok[i]] = log_slope(points[ok[a]], points[ok[b]]);
  }
  return result;
}

// The point's own rule is the boundary's central one (find_boundary): |delta| within the tolerance.
// The error multiplier places the boundary's band (kstar_c_low, kstar_c_high) and says in the reason
// whether the error bar reaches across the tolerance; it does not move the label. (Labels had taken
// |delta| - m err instead, so that a series could be `inertial` at its top k* while its boundary said
// never-inertial.)
bool within_tolerance(const Measured& delta, const ClassificationRules& rules) {
  return std::abs(delta.mean) <= rules.tolerance;
}

// ", not by m errors" / ", but within m errors of it" where m error bars reach across the tolerance.
std::string error_bar_note(const Measured& delta, const ClassificationRules& rules, bool within) {
  const double reach = rules.error_multiplier * known_error(delta);
  if (!(reach > 0.0)) return {};
  const double w = std::abs(delta.mean);
  if (within && w + reach > rules.tolerance) return fmt::format(", not by {} errors", num(rules.error_multiplier));
  if (!within && w - reach <= rules.tolerance)
    return fmt::format(", but within {} errors of it", num(rules.error_multiplier));
  return {};
}

bool quasistatic(const SoftPoint& point, const Measured& slope, const ClassificationRules& rules) {
  return slope.mean > rules.quasistatic_slope && point.enduring_stress_fraction >= rules.persistent_stress_fraction;
}

// Applies the label rules in order; the first that applies decides.
void label(ClassifiedPoint& out, const SoftPoint& point, const HardReference& hard, const char* delta_name,
           const ClassificationRules& rules) {
  if (!point.ok) {
    out.regime = Regime::no_data;
    out.reason = fmt::format("the soft case did not finish with state ok (state {})",
                             point.state.empty() ? "unknown" : point.state);
  } else if (quasistatic(point, out.slope, rules)) {
    out.regime = Regime::elastic_quasistatic;
    out.reason = fmt::format("slope {} +- {} > {} and {} of the stress in enduring contacts", num(out.slope.mean),
                             num(out.slope.error), num(rules.quasistatic_slope), num(point.enduring_stress_fraction));
  } else if (!hard.ok) {
    out.regime = Regime::hard_model_fails;
    out.reason = fmt::format("the hard reference is not ok (state {})", hard.state.empty() ? "unknown" : hard.state);
  } else if (std::isnan(out.delta.mean)) {
    // Without a delta no tolerance can be applied; calling it elastic-inertial would be a guess.
    out.regime = Regime::no_data;
    out.reason = "no finite delta (a stress of the soft or hard case is missing or the hard one is zero)";
  } else if (within_tolerance(out.delta, rules)) {
    out.regime = Regime::inertial;
    out.reason = fmt::format("|{}| = {} +- {} within tolerance {}{}", delta_name, num(std::abs(out.delta.mean)),
                             num(out.delta.error), num(rules.tolerance), error_bar_note(out.delta, rules, true));
  } else {
    out.regime = Regime::elastic_inertial;
    out.reason = fmt::format("|{}| = {} +- {} outside tolerance {}{} (slope {} +- {})", delta_name,
                             num(std::abs(out.delta.mean)), num(out.delta.error), num(rules.tolerance),
                             error_bar_note(out.delta, rules, false), num(out.slope.mean), num(out.slope.error));
  }
}

// Where one curve w(k*) crosses the tolerance, scanning down from the largest k* (the hard limit
// is k* -> infinity, so the inertial side is the top of the sweep).
struct Crossing {
  Boundary::Kind kind;
  double kstar = NAN; // set for `crossed` only
};
Crossing crossing(std::span<const double> kstar, std::span<const double> w, double tolerance) {
  const auto within = [&](double wi) { return wi <= tolerance; };
  if (std::all_of(w.begin(), w.end(), within)) return {Boundary::Kind::inertial_everywhere};
  if (std::none_of(w.begin(), w.end(), within)) return {Boundary::Kind::never_inertial};
  std::size_t i = w.size() - 1;
  while (within(w[i])) --i;                                       // stops: some w is outside
  if (i + 1 == w.size()) return {Boundary::Kind::never_inertial}; // the top of the sweep is outside
  // w[i] > tolerance >= w[i + 1], so the fraction is in (0, 1].
  const double fraction = (w[i] - tolerance) / (w[i] - w[i + 1]);
  const double ln_kc = std::log(kstar[i]) + fraction * (std::log(kstar[i + 1]) - std::log(kstar[i]));
  return {Boundary::Kind::crossed, std::exp(ln_kc)};
}

} // namespace

std::string_view to_string(Regime regime) {
  switch (regime) {
  case Regime::inertial:
    return "inertial";
  case Regime::elastic_inertial:
    return "elastic-inertial";
  case Regime::elastic_quasistatic:
    return "elastic-quasistatic";
  case Regime::hard_model_fails:
    return "hard-model-fails";
  case Regime::no_data:
    return "no-data";
  }
  return "unknown";
}

std::string_view to_string(Boundary::Kind kind) {
  switch (kind) {
  case Boundary::Kind::crossed:
    return "crossed";
  case Boundary::Kind::inertial_everywhere:
    return "inertial-everywhere";
  case Boundary::Kind::never_inertial:
    return "never-inertial";
  case Boundary::Kind::undefined:
    return "undefined";
  }
  return "unknown";
}

void validate(const ClassificationRules& rules) {
  require_in_range("study.tolerance", rules.tolerance, ClassificationRules::tolerance_range());
  require_in_range("study.error_multiplier", rules.error_multiplier, ClassificationRules::error_multiplier_range());
  require_in_range("study.quasistatic_slope", rules.quasistatic_slope, ClassificationRules::quasistatic_slope_range());
  require_in_range("study.persistent_stress_fraction", rules.persistent_stress_fraction,
                   ClassificationRules::persistent_stress_fraction_range());
}

Measured ratio_minus_one(const Measured& a, const Measured& b) {
  if (std::isnan(a.mean) || std::isnan(b.mean) || b.mean == 0.0) return {};
  const double ratio = a.mean / b.mean;
  // |a/b| sqrt((ea/a)^2 + (eb/b)^2), written so that a = 0 still has the error ea/|b|.
  const double from_a = a.error / b.mean;
  const double from_b = ratio * b.error / b.mean;
  return {ratio - 1.0, std::sqrt(from_a * from_a + from_b * from_b)};
}

std::vector<ClassifiedPoint> classify_series(std::vector<SoftPoint> points, const HardReference& hard,
                                             const ClassificationRules& rules) {
  std::stable_sort(points.begin(), points.end(),
                   [](const SoftPoint& a, const SoftPoint& b) { return kstar_less(a.kstar, b.kstar); });
  const auto slope = slopes(points);
  std::vector<ClassifiedPoint> result(points.size());
  for (std::size_t j = 0; j < points.size(); ++j) {
    const SoftPoint& point = points[j];
    ClassifiedPoint& out = result[j];
    out.kstar = point.kstar;
    out.slope = slope[j];
    // A failed soft case's stresses are not a measurement: its deltas stay NaN, so that it can
    // never move the boundary.
    if (hard.ok && point.ok) {
      out.delta_tau = ratio_minus_one(point.tau_bagnold, hard.tau_bagnold);
      out.delta_p = ratio_minus_one(point.p_bagnold, hard.p_bagnold);
    }
    const Chosen chosen = larger_delta(out.delta_tau, out.delta_p);
    out.delta = chosen.delta;
    label(out, point, hard, chosen.name, rules);
  }
  return result;
}

Boundary find_boundary(const std::vector<ClassifiedPoint>& series, const ClassificationRules& rules) {
  std::vector<const ClassifiedPoint*> usable;
  for (const auto& p : series)
    if (std::isfinite(p.delta.mean) && p.kstar > 0.0 && std::isfinite(p.kstar)) usable.push_back(&p);
  if (usable.empty()) return {};
  std::stable_sort(usable.begin(), usable.end(),
                   [](const ClassifiedPoint* a, const ClassifiedPoint* b) { return a->kstar < b->kstar; });

  const double m = rules.error_multiplier;
  std::vector<double> kstar, w, w_low, w_high;
  for (const auto* p : usable) {
    const double wi = std::abs(p->delta.mean);
    const double shift = m == 0.0 ? 0.0 : m * known_error(p->delta); // m = 0 ignores even an infinite error
    kstar.push_back(p->kstar);
    w.push_back(wi);
    w_low.push_back(std::max(wi - shift, 0.0));
    w_high.push_back(wi + shift);
  }
  const double smallest = kstar.front(), largest = kstar.back();

  Boundary boundary;
  const Crossing central = crossing(kstar, w, rules.tolerance);
  boundary.kind = central.kind;
  boundary.kstar_c = central.kstar;

  // The lower bound: never within -> the boundary is above the largest k*; within everywhere ->
  // nothing in the sweep bounds it from below.
  const Crossing low = crossing(kstar, w_low, rules.tolerance);
  if (low.kind == Boundary::Kind::crossed) boundary.kstar_c_low = low.kstar;
  else if (low.kind == Boundary::Kind::never_inertial) boundary.kstar_c_low = largest;

  // The upper bound: within everywhere -> the boundary is below the smallest k*; never within ->
  // nothing in the sweep bounds it from above.
  const Crossing high = crossing(kstar, w_high, rules.tolerance);
  if (high.kind == Boundary::Kind::crossed) boundary.kstar_c_high = high.kstar;
  else if (high.kind == Boundary::Kind::inertial_everywhere) boundary.kstar_c_high = smallest;
  return boundary;
}

} // namespace bagnold::studies
