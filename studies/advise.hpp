#pragma once
// Advice from a computed regime map: for one material and flow, where on the map it lies (k*, t_c,
// t_c omega), its regime, and the error a hard-particle simulation of it would make. The map is held
// in plain structs (RegimeMap) so that every rule can be tested without files; load_regime_map reads
// a study's output folder into them. docs/advise.md describes the rules.
//
// Interpolation: within a series (fixed nu) in ln k* -- t_c omega in ln-ln, the deltas and their
// errors linearly -- then linearly in nu between the two series around the query. Nothing is
// extrapolated: outside a series' k* sweep the stiffest (or softest) case gives a bound, and a nu
// outside the map's series is refused.
#include <cmath>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "common/contact_laws.hpp" // ContactLawKind
#include "common/material.hpp"

namespace bagnold::studies {

// What a map's soft cases share besides nu and k*: a map answers only for a material like this.
struct MapMaterial {
  int dimension = 3;
  double restitution = NAN; // material.e as given (not the clamped realisation)
  double friction = NAN;
  double ks_over_k = NAN;
  ContactLawKind law = ContactLawKind::linear;
  double tangential_damping = 0.0;
  bool clamp_attraction = false;
  bool operator==(const MapMaterial&) const = default;
};

// A value with its standard error; NaN when unknown.
struct MapValue {
  double mean = NAN;
  double error = NAN;
};

// One soft point of the map (a row of regime_map.csv) and the material of its soft case.
struct MapPoint {
  std::string series;
  double nu = NAN;
  double kstar = NAN;
  std::string case_id; // the soft case (cases/<case_id>/)
  std::string regime;  // as the map writes it: inertial, elastic-inertial, ..., no-data
  double tc_omega = NAN;
  MapValue delta_tau, delta_p, delta;
  MapMaterial material;
};

// A row of boundary.csv: where |delta| crosses the tolerance along one series.
struct MapBoundary {
  std::string series;
  double nu = NAN;
  std::string kind; // crossed, inertial-everywhere, never-inertial, undefined
  double kstar_c = NAN, kstar_c_low = NAN, kstar_c_high = NAN;
  double tolerance = NAN;
};

struct RegimeMap {
  std::string source = "the map"; // the folder, for messages
  std::vector<MapPoint> points;
  std::vector<MapBoundary> boundaries; // may be empty (no boundary.csv)
};

// Reads DIR/regime_map.csv and DIR/cases.csv (the soft cases' material) and, when present,
// DIR/boundary.csv. InputError naming the folder or file when the folder or a table is missing or a
// soft case of the map is not in cases.csv.
RegimeMap load_regime_map(const std::filesystem::path& dir);

// The user's material and flow. A stiffness is K (linear law) or Young's modulus and Poisson ratio
// (Hertz). The optional fields are checked against the map when given and taken from it otherwise.
struct AdviceQuery {
  double diameter = NAN;
  double density = NAN;
  std::optional<double> stiffness;
  std::optional<double> youngs_modulus, poisson_ratio;
  double restitution = NAN;
  double friction = NAN;
  double shear_rate = NAN;
  double nu = NAN;
  std::optional<int> dimension;
  std::optional<double> ks_over_k;
  std::optional<double> tangential_damping;
  std::optional<bool> clamp_attraction;
};

// Checks the query's own values (InputError naming the option, the value and the allowed range).
void check_query(const AdviceQuery& query);

// The map's material the query matches: every field of the query that the map's soft cases fix must
// agree with one of the map's values (InputError naming the field, the user's and the map's values
// and the study command that computes a map for the user's value); fields the query leaves out are
// taken from the map when it has one value for them.
MapMaterial match_material(const RegimeMap& map, const AdviceQuery& query);

// The user's material built with the map's law settings: validates it and gives k* and t_c.
Material user_material(const AdviceQuery& query, const MapMaterial& material);

// How an estimate relates to the truth. Outside a series' k* sweep only a bound is known: the magnitude
// of a delta at most (stiffer) or at least (softer) that of the edge case, t_c omega below or above it.
enum class Bound { estimate, at_most, at_least, unknown };
std::string to_string(Bound bound); // "estimate", "at-most", "at-least", "unknown"

struct Estimate {
  double value = NAN;
  double error = NAN;
  Bound bound = Bound::unknown;
};

// The boundary k*_c at the query's nu, from boundary.csv.
struct BoundaryAdvice {
  bool known = false; // k*_c (and its band, where finite) interpolated at nu
  double kstar_c = NAN, kstar_c_low = NAN, kstar_c_high = NAN;
  double tolerance = NAN;
  std::string statement;          // where k* lies relative to it, in words (or why it is unknown)
  std::vector<std::string> kinds; // the boundary kind of each series it is read from
};

struct Interpolation {
  Estimate tc_omega;
  Estimate delta_tau, delta_p, delta;
  std::string regime;                    // a regime word, or "unknown"
  std::vector<std::string> alternatives; // other regimes among the neighbours: near a boundary
  std::vector<MapPoint> sources;         // the map points the values come from
  std::vector<std::string> notes;        // out-of-sweep statements, gaps in the data
  BoundaryAdvice boundary;
  [[nodiscard]] bool near_boundary() const { return !alternatives.empty(); }
};

// Interpolates the map points of `material` at (nu, k*). InputError when nu is outside the map's
// series (naming --nu, the value, the map's range and how to compute a wider map).
Interpolation interpolate(const RegimeMap& map, const MapMaterial& material, double nu, double kstar);

struct Advice {
  MapMaterial material; // the map's (and so the user's) law settings
  double kstar = NAN;
  double tc = NAN;            // contact time of two particles of diameter d, in the user's units
  double tc_shear_rate = NAN; // t_c gammadot
  Interpolation map;
};

// check_query, match_material, user_material and interpolate together.
Advice advise(const RegimeMap& map, const AdviceQuery& query);

// The advice as a readable report, and as a CSV table of one row.
std::string advice_report(const Advice& advice, const AdviceQuery& query, const std::string& map_source);
std::string advice_csv(const Advice& advice, const AdviceQuery& query);

} // namespace bagnold::studies
