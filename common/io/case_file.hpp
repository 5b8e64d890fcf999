#pragma once
// Case files: one simulation described as INI, read with Boost.program_options.
//
//   [state]     D, N, nu, seed, polydispersity, temperature
//   [material]  d, rho_p, e, mu, ks_over_k, tangential_damping, law, youngs_modulus, poisson_ratio,
//               clamp_attraction
//   [flow]      shear_rate, kstar | K
//   [engine]    type, dt_fraction, skin, tc_model, tc, beta0, tc_share_limit
//   [run]       warmup_strain, measure_strain | warmup_time, measure_time,
//               sample_interval, snapshot_interval, checkpoint_interval
//
// Every key can be overridden from the command line as "section.key=value" (`--set`); overrides
// win over the file. The structs below hold the case fully resolved: a default is a member
// initialiser, a key without a default is a std::optional that stays empty when not given.
// Values are checked here only as far as the case file itself can tell (ranges, words, which keys
// go together); physics that needs the whole material (2 m_p K > C^2, ...) is the Material's job.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "common/contact_laws.hpp" // ContactLawKind
#include "common/material.hpp"
#include "common/packing.hpp"

namespace bagnold {

struct StateSection {
  int D = 3;                         // 2 (disks) or 3 (spheres)
  std::size_t N = 1000;              // number of particles, >= 2
  std::optional<double> nu;          // solid fraction in (0, 1); required
  std::uint64_t seed = 1;            // seeds the packing and initial velocities
  double polydispersity = 0.0;       // relative spread of diameters, [0, 0.5]
  std::optional<double> temperature; // initial granular temperature per unit mass, >= 0

  bool operator==(const StateSection&) const = default;
};

struct MaterialSection {
  double d = 1.0;                        // mean particle diameter, > 0
  double rho_p = 1.0;                    // particle density, > 0
  std::optional<double> e;               // normal restitution in (0, 1]; required
  double mu = 0.0;                       // Coulomb friction, >= 0
  double ks_over_k = 0.2857142857142857; // tangential / normal stiffness (2/7), >= 0
  ContactLawKind law = ContactLawKind::linear;
  std::optional<double> youngs_modulus; // hertz only, > 0
  std::optional<double> poisson_ratio;  // hertz only, in (-1, 0.5)
  bool clamp_attraction = false;        // drop the dashpot's pull at the end of a contact
  double tangential_damping = 0.0;      // tangential dashpot / normal dashpot coefficient, >= 0

  bool operator==(const MaterialSection&) const = default;
};

struct FlowSection {
  double shear_rate = 1.0;     // >= 0; 0 means no shear
  std::optional<double> kstar; // K / (rho_p d^D shear_rate^2), > 0; needs shear
  std::optional<double> K;     // normal stiffness, > 0; exactly one of kstar and K

  bool operator==(const FlowSection&) const = default;
};

enum class EngineType { soft, hard };

struct EngineSection {
  EngineType type = EngineType::soft;
  double dt_fraction = 0.02;            // soft: time step / contact time, (0, 0.2]
  double skin = 0.2;                    // soft: Verlet-list skin in diameters, > 0
  bool tc_model = true;                 // hard: TC model against inelastic collapse ("on"/"off")
  std::optional<double> tc;             // hard: the TC model's contact time, > 0 (else from K)
  std::optional<double> beta0;          // hard: Walton's sticking restitution in [-1, 1] (else the material's)
  std::optional<double> tc_share_limit; // hard: end as tc-dominated above this share of TC-elastic collisions

  bool operator==(const EngineSection&) const = default;
};

// With shear the run is measured in strain (shear_rate * time), without shear in time.
// sample_interval, snapshot_interval and checkpoint_interval use the same unit as the run.
// After parse_case the warm-up of the run's kind is always set (0 when not given).
struct RunSection {
  // At most this many samples in a measurement: each is kept until the run ends (for the block
  // averages and the timeseries), so an interval too short for the measurement would fill the memory.
  static constexpr double most_samples = 1e6;
  // At most this many checkpoints in a run: each writes the whole state, and an interval below the
  // clock's resolution (1e-17 at strain 0.2) had made a run write checkpoints for ever without moving.
  static constexpr double most_checkpoints = 1e6;

  std::optional<double> warmup_strain;   // >= 0, with shear
  std::optional<double> measure_strain;  // > 0, with shear; required then
  std::optional<double> warmup_time;     // >= 0, without shear
  std::optional<double> measure_time;    // > 0, without shear; required then
  std::optional<double> sample_interval; // in [measure / most_samples, measure]; empty: the engine's own choice
  double snapshot_interval = 0.0;        // >= 0; 0 = no snapshots
  double checkpoint_interval = 0.0;      // 0 = none, or at least (warm-up + measurement) / most_checkpoints

  bool operator==(const RunSection&) const = default;
};

struct Case {
  StateSection state;
  MaterialSection material;
  FlowSection flow;
  EngineSection engine;
  RunSection run;

  bool operator==(const Case&) const = default;
};

// Parses INI text, applies the overrides ("section.key=value", in order), fills the defaults that
// depend on other keys and validates. `source` names the text in error messages (a file name), and
// `overrides_source` the overrides (a study's come from --set and from its sweep).
// Throws InputError naming the field, the value as given and what is allowed.
Case parse_case(std::string_view ini_text, const std::vector<std::string>& overrides = {},
                std::string_view source = "<case>", std::string_view overrides_source = "--set");

// Reads and parses a case file; InputError if it cannot be read.
Case read_case(const std::filesystem::path& file, const std::vector<std::string>& overrides = {});

// The fully resolved case as INI: every key with its value, defaults written out, keys without a
// value commented out. parse_case(to_ini(c)) == c for every case parse_case returns; doubles are
// written shortest round-trip.
std::string to_ini(const Case& c);

// Every key of the case in file order, as ("section.key", text); the text is empty for a key without
// a value. The same words and numbers as to_ini (what a results table lists as the case's inputs).
std::vector<std::pair<std::string, std::string>> case_fields(const Case& c);

// Ranges of every field and the rules across fields (which keys go together). parse_case calls it;
// call it again after building or editing a Case in code.
void validate_case(const Case& c);

// The words used in case files.
std::string_view to_string(ContactLawKind law);
std::string_view to_string(EngineType type);

// What the Material needs from a case: [material] plus D, the shear rate and the stiffness.
MaterialInput material_input(const Case& c);

// What make_packing needs from a case: N, nu, the diameter, polydispersity and density.
PackingSpec packing_spec(const Case& c);

// Everything that can be checked before a run starts: the case, the material and the packing.
void check_case_can_run(const Case& c);

// One warning for each [engine] key that the engine of engine.type does not read but that is set away
// from its default (engine.skin or engine.dt_fraction in a hard run; engine.tc_model = off, engine.tc,
// engine.beta0 or engine.tc_share_limit in a soft run), and engine.beta0 in a hard run at material.mu = 0,
// where it has no effect, so that it is not ignored silently. Warnings,
// not errors: a study's hard case inherits its series' soft keys, and its case.ini must re-run.
std::vector<std::string> ignored_engine_keys(const Case& c);

} // namespace bagnold
