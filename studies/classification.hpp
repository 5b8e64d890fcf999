#pragma once
// The regime of each point of the map, from measured stresses alone (no engine, no files): pure
// functions, so that every rule can be tested on synthetic inputs. The rules, thresholds and the
// boundary interpolation are documented in docs/regime-classification.md; ClassificationRules
// holds every threshold (a study's [study] section sets them).
#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include "common/errors.hpp"

namespace bagnold::studies {

enum class Regime {
  inertial,            // the hard-particle model holds: |delta| within the tolerance
  elastic_inertial,    // stress depends on softness; Campbell's scaling tau d/K ~ k*^-1/2
  elastic_quasistatic, // tau d/K independent of k*, persistent contact network
  hard_model_fails,    // the hard reference collapsed, jammed or could not run
  no_data,             // the soft case itself did not finish
};
std::string_view to_string(Regime regime); // "inertial", "elastic-inertial", ...

struct ClassificationRules {
  double tolerance = 0.05;                 // |delta| allowed for `inertial`
  double error_multiplier = 1.0;           // m: the boundary band where |delta| -+ m err crosses the tolerance
  double quasistatic_slope = -0.25;        // d ln(tau d/K) / d ln k* above this: quasi-static candidate
  double persistent_stress_fraction = 0.5; // ... and at least this share of stress in enduring contacts

  // The allowed values (validate, and the study file's keys when they are read).
  static Range tolerance_range() { return Range::open(0.0, 1.0); }
  static Range error_multiplier_range() { return Range::non_negative(); }
  static Range quasistatic_slope_range() { return Range::open(-1.0, 0.5); }
  static Range persistent_stress_fraction_range() { return Range::closed(0.0, 1.0); }
};

// Throws InputError naming the study-file key (study.tolerance, study.error_multiplier,
// study.quasistatic_slope, study.persistent_stress_fraction) unless tolerance is in (0, 1),
// error_multiplier >= 0, quasistatic_slope in (-1, 0.5) and persistent_stress_fraction in [0, 1].
void validate(const ClassificationRules& rules);

// A mean and its standard error; NaN when unknown.
struct Measured {
  double mean = NAN;
  double error = NAN;
};

// One soft case of a series (a series: fixed nu and everything else, k* varying).
struct SoftPoint {
  double kstar = NAN;
  bool ok = false;   // the case finished with state ok
  std::string state; // its state word, for the reason text ("unstable-step", "failed: ...")
  Measured tau_bagnold, p_bagnold;
  Measured tau_elastic; // tau d / K
  double enduring_stress_fraction = NAN;
};

// The hard-limit case of a series.
struct HardReference {
  bool ok = false;   // finished with state ok (not collapsed, not failed)
  std::string state; // its state word, for the reason text ("collapsed", "failed: ...")
  Measured tau_bagnold, p_bagnold;
};

struct ClassifiedPoint {
  double kstar = NAN;
  Measured delta_tau; // tau*_soft / tau*_hard - 1
  Measured delta_p;   // p*_soft / p*_hard - 1
  Measured delta;     // whichever of the two is larger in magnitude: what the tolerance is applied to
  Measured slope;     // d ln(tau d/K) / d ln k*, central differences (one-sided at the ends)
  Regime regime = Regime::no_data;
  std::string reason; // the rule that decided, in words, with the numbers
};

// Classifies the soft points of one series against its hard reference. Points may come in any
// order; the result is sorted by k*. Deltas are NaN where the hard reference or the soft point is
// not ok. Labels, first that applies: no_data (soft not ok), elastic_quasistatic (slope and
// enduring stress), hard_model_fails (hard not ok), no_data (no finite delta), inertial (the central
// |delta| within the tolerance, as the boundary's kind and kstar_c take it), elastic_inertial.
std::vector<ClassifiedPoint> classify_series(std::vector<SoftPoint> points, const HardReference& hard,
                                             const ClassificationRules& rules);

// Where |delta| crosses the tolerance, interpolated in ln k*.
struct Boundary {
  enum class Kind {
    crossed,             // kstar_c within the sweep
    inertial_everywhere, // |delta| within tolerance at every k*: kstar_c below the sweep
    never_inertial,      // never within tolerance: kstar_c above the sweep
    undefined,           // no delta (hard reference failed or too few points)
  };
  Kind kind = Kind::undefined;
  double kstar_c = NAN; // the crossing of |delta| (central values); NaN unless kind == crossed
  // The crossing of max(|delta| - m err, 0): a lower bound on kstar_c. The largest k* when that
  // curve is never within (the boundary lies above the sweep); NaN when it is within everywhere
  // (no lower bound inside the sweep).
  double kstar_c_low = NAN;
  // The crossing of |delta| + m err: an upper bound on kstar_c. The smallest k* when that curve is
  // within everywhere (the boundary lies below the sweep); NaN when it is never within (no upper
  // bound inside the sweep).
  double kstar_c_high = NAN;
};
std::string_view to_string(Boundary::Kind kind); // "crossed", "inertial-everywhere", ...

Boundary find_boundary(const std::vector<ClassifiedPoint>& series, const ClassificationRules& rules);

// a/b - 1 with its error (a/b) sqrt((ea/a)^2 + (eb/b)^2) from independent relative errors. NaN in
// gives NaN out; b == 0 gives NaN.
Measured ratio_minus_one(const Measured& a, const Measured& b);

} // namespace bagnold::studies
