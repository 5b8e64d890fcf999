#pragma once
// From a study to the list of cases it runs: matched soft and hard cases built from one base case,
// so that a pair differs only in the engine (same seed, same initial state, same protocol, the same
// Material behind both laws).
//
// For every series (one value of each swept key that is not a stiffness key, state.nu among them):
//   - a soft case at every stiffness (one value of each swept stiffness key);
//   - the hard limit: the series' stiffest soft case run by the hard engine, with the Material's
//     matched hard law (the soft law's realised e and mu; Walton's beta0 calibrated on the soft law's
//     oblique collisions, studies/tangential_calibration.hpp, or its closed form) and the TC model's
//     t_c = study.hard_tc_fraction x the stiffest soft case's contact time (the TC model only guards
//     against collapse there);
//   - with study.hard_bridge = on, a hard case at every soft case's stiffness whose TC model uses
//     that case's own contact time.
#include <cmath>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "common/io/case_file.hpp"
#include "studies/study_spec.hpp"

namespace bagnold::studies {

enum class CaseRole { soft, hard_limit, hard_bridge };
std::string_view to_string(CaseRole role); // "soft", "hard_limit", "hard_bridge"

struct StudyCase {
  std::size_t index = 0; // position in the study's list (tables are sorted by it)
  std::string id;        // readable and unique: the case's folder name and table key
  CaseRole role = CaseRole::soft;
  std::string series; // the map line it belongs to, e.g. "nu=0.3"
  double nu = 0.0;
  double map_kstar = 0.0;    // the k* it stands for; +inf for the hard limit
  double contact_time = 0.0; // t_c of the soft law at this stiffness (the TC time for hard cases)
  Case resolved;
  std::string text;               // to_ini(resolved): what the case folder's case.ini holds
  std::string hash;               // 16 hex digits of FNV-1a 64 over text: identity for resuming
  double cost = 0.0;              // estimated seconds on one core, for ordering and time-left estimates
  double beta0_closed_form = NAN; // hard cases: the closed-form beta0 beside the one they use
};

// Builds and checks every case (case keys, materials, packings) before anything runs: InputError
// naming the case and the field on the first bad one, or when two soft cases of a series have the
// same k*.
std::vector<StudyCase> expand_study(const StudySpec& spec);

// FNV-1a 64 of the bytes as 16 hex digits.
std::string fingerprint(std::string_view bytes);

} // namespace bagnold::studies
