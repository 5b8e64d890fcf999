#pragma once
// Study files: a sweep of matched hard/soft cases described as INI.
//
//   [study]   name, tolerance, error_multiplier, quasistatic_slope, persistent_stress_fraction,
//             hard_bridge, hard_tc_fraction, hard_beta0, tc_elastic_limit
//   [state] [material] [flow] [engine] [run]   the base case, as in a case file (docs/case-files.md)
//   [sweep]   section.key = list of values for any case key:
//               state.nu = 0.30, 0.40, 0.50         a list
//               flow.kstar = logspace(1e2, 1e6, 5)  n values evenly spaced in log, ends included
//               state.nu = linspace(0.3, 0.6, 4)    n values evenly spaced, ends included
//
// Every case of the study is the base case with one value of every swept key (the full product).
// Keys that set the stiffness (flow.kstar, flow.K, flow.shear_rate, material.youngs_modulus,
// material.poisson_ratio, material.d, material.rho_p) move a case along k*; the other swept keys
// (state.nu and anything else) pick its series, a line of the map. Command-line overrides
// "section.key=value" change the base case, "study.key=value" the [study] section and
// "sweep.section.key=list" replace (or add) a swept key.
#include <string>
#include <string_view>
#include <vector>

#include "studies/classification.hpp"

namespace bagnold::studies {

struct SweepAxis {
  std::string key;                 // "section.key", a case key
  std::vector<std::string> values; // as they will be applied ("0.3", "1e+06"); at least one
  bool operator==(const SweepAxis&) const = default;
};

struct StudySettings {
  std::string name = "regime-map"; // for titles and messages
  ClassificationRules rules;
  // Also a hard case at every k* whose TC model uses that k*'s own contact time: the bridge between
  // the engines (Luding & McNamara's TC model as a stand-in for finite contact duration).
  bool hard_bridge = false;
  // The hard-limit case's TC contact time as a fraction of the stiffest soft case's, [1e-9, 1]: the TC
  // model only guards against collapse there, so it must not be softer than any soft case. The share
  // of collisions it makes elastic biases the stresses by about as much: at nu = 0.35 (k* = 1e6) it
  // is 3.5 % at fraction 1 and 0.3 % at 0.1; at nu = 0.5, 26 %, 6.5 % and 1.1 % at 1, 0.1, 0.01.
  double hard_tc_fraction = 0.01;
  // A hard limit whose TC model makes more than this share of its collisions elastic is stopped and
  // labelled tc-dominated (its stresses would be the regulariser's: hard-model-fails), (0, 1].
  double tc_elastic_limit = 0.025;
  // The hard cases' Walton beta0: calibrated on the soft law's oblique collisions
  // (studies/tangential_calibration.hpp), or the closed form -cos(omega_t t_c).
  bool calibrate_beta0 = true;
};

struct StudySpec {
  StudySettings settings;
  std::string base_case;                   // the case sections as INI text (swept keys may be missing)
  std::vector<std::string> base_overrides; // "section.key=value", applied after the text
  std::vector<SweepAxis> sweep;            // in file order
};

// Parses a study; `source` names the text in messages. Throws InputError naming the field, the value
// and what is allowed. Cases themselves are checked when they are built (matched_cases.hpp).
StudySpec parse_study(std::string_view ini_text, const std::vector<std::string>& overrides = {},
                      std::string_view source = "<study>");

// The embedded default regime map (3D, e = 0.7, mu = 0.5, Ks/K = 2/7, nu 0.30 ... 0.60,
// k* 1e2 ... 1e6) or, with quick, the small sweep that tests and first-time users run.
std::string default_study_text(bool quick);

// The values of "logspace(a, b, n)", "linspace(a, b, n)" or "x, y, z" for the key named `field`.
std::vector<std::string> parse_sweep_values(std::string_view field, std::string_view text);

// True for the keys that move a case along k* rather than pick its series.
bool is_stiffness_key(std::string_view key);

// The [study] and [sweep] sections as INI text with every setting written out.
std::string settings_ini(const StudySpec& spec);

} // namespace bagnold::studies
