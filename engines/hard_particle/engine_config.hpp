#pragma once
// What a hard-particle run needs beyond particles and box: the collision law, the TC model, sampling
// and the collapse watchdog.
#include <cstddef>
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
  // (~5-15 partners) instead of 27 cells (~25). Under shear the image centres move, so cells are used.
  // The shell trades rebuilds (a gather of 27 cells and a filter of every candidate) against longer
  // lists: 0.3 against 0.15, time-sliced A/B in collisions/s, 3D eta = 0.45: N = 1000 +7 %, 4000 +10 %,
  // 1e5 +15 %, 1e6 +12 %; eta = 0.30 N = 4000 +19 %; 2D N = 4000 +39 % (nu 0.45), +20 % (nu 0.7).
  // 0.25 and 0.35 were within 2-4 % of 0.3, each losing somewhere (docs/hard-engine.md, fifth round).
  // Unset: default_shell, or in a box too small for 4 cells of d (1 + 2 s) per side the largest s that
  // fits (not below smallest_fitted_shell); set: exactly that, in (0, 1].
  bool neighbour_lists = true;
  std::optional<double> shell;
  static constexpr double default_shell = 0.3;
  static constexpr double smallest_fitted_shell = 0.05;
  // The shell used (in largest diameters d) for a box whose shortest side is shortest_side.
  [[nodiscard]] double shell_for(double shortest_side, double d) const;

  // Storage re-sort: every reorder_interval collisions per particle (0: never) the particles' storage is
  // renumbered along the Morton curve of their cells again, as the order the engine starts with decays
  // by diffusion (a prediction reads ~10-40 partners; scattered, each is a cache miss at large N). It
  // renames particles only, so the dynamics is bit for bit the same with any interval. Unset: 30 below
  // reorder_often_from particles, 10 from there, where a decayed order costs more than a re-sort
  // (time-sliced A/B, 30 against 10: N = 4000 1.032, 1e5 1.029, 3e5 1.017, 1e6 0.994;
  // docs/hard-engine.md).
  std::optional<double> reorder_interval;
  static constexpr std::size_t reorder_often_from = 524288;
  // The interval used for n particles.
  [[nodiscard]] double reorder_interval_for(std::size_t n) const {
    if (reorder_interval) return *reorder_interval;
    return n < reorder_often_from ? 30.0 : 10.0;
  }

  // Time between measurement samples (each closes a stress window and records temperatures).
  double sample_interval = 1.0;
  // Samples from time 0 on; false: none until HardEngine::begin_measurement() (a run's warm-up, whose
  // samples would be dropped: each costs O(N), and a short interval over a long warm-up would spend the
  // run's time and memory on them).
  bool sample_from_start = true;

  // Watchdog: every watchdog_events events (0: 20 N, at least 10^4) the collision rate per particle
  // over that span is compared with watchdog_factor times the Enskog rate at the present temperature
  // (clusters raise the local rate by g0 ratios of order 10); beyond it, from at least 20 collisions
  // in the span (a dilute gas's span may expect far less than one), or with simulated time standing
  // still, the run ends as `collapsed`.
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
