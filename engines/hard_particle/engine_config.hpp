#pragma once
// What a hard-particle run needs beyond particles and box: the collision law, the TC model, sampling
// and the collapse watchdog.
#include <cstdint>
#include <optional>
#include <string_view>

#include "common/contact_laws.hpp"
#include "common/material.hpp"

namespace bagnold::hard {

struct HardEngineConfig {
  CollisionLaw law = CollisionLaw::smooth(1.0);

  // TC model (Luding & McNamara 1998, VALIDATION 6): a collision is elastic when either partner
  // collided less than tc_duration ago. On by default for a dissipative law; then tc_duration is
  // required (the matched soft contact time, see from_material, or set directly).
  bool tc_model = true;
  std::optional<double> tc_duration;

  // Neighbour lists (Verlet lists for event-driven dynamics) in a box without shear: each particle
  // lists the particles whose shell centres lie within a_i + a_j + 2 s, s = shell * (largest
  // diameter), and rebuilds its list when it leaves its shell (a sphere of radius s about the centre).
  // Pairs not listed cannot touch while both stay in their shells. A prediction then tests the list
  // (~5-10 partners) instead of 27 cells (~25). Under shear the image centres move, so cells are used.
  bool neighbour_lists = true;
  double shell = 0.15;

  // Storage re-sort: every reorder_interval collisions per particle (0: never) the particles' storage is
  // renumbered along the Morton curve of their cells again, as the order the engine starts with decays
  // by diffusion (a prediction reads ~10-40 partners; scattered, each is a cache miss at large N). It
  // renames particles only, so the dynamics is bit for bit the same with any interval.
  double reorder_interval = 10.0;

  // Time between measurement samples (each closes a stress window and records temperatures).
  double sample_interval = 1.0;

  // Watchdog: every watchdog_events events (0: 20 N, at least 10^4) the collision rate per particle
  // over that span is compared with watchdog_factor times the Enskog rate at the present temperature
  // (clusters raise the local rate by g0 ratios of order 10); beyond it, or with simulated time
  // standing still, the run ends as `collapsed`.
  std::uint64_t watchdog_events = 0;
  double watchdog_factor = 100.0;

  // The law of a matched pair: realised e, mu, beta0, and t_c of the soft contact when it has one.
  static HardEngineConfig from_material(const Material& material);

  // Dissipative laws are those the TC model acts on.
  [[nodiscard]] bool dissipative() const;
  // Whether this run applies the TC model (checks that t_c is known; InputError otherwise).
  [[nodiscard]] bool uses_tc_model() const;
};

enum class RunState { running, collapsed };

std::string_view to_string(RunState s);

} // namespace bagnold::hard
