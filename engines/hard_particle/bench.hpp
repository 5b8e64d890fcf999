#pragma once
// Throughput of the hard-particle engine on a standard case (for `bagnold bench hard`): a random
// packing at solid fraction nu, Maxwellian velocities at T = 1 (plus the shear profile), 10 collisions
// per particle of warm-up, then `collisions_per_particle` timed collisions per particle. Rates per second
// of wall-clock time and per second of the thread's CPU time (CLOCK_THREAD_CPUTIME_ID) over the event
// loop: the latter is what other work on a shared machine does not disturb.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "engines/hard_particle/engine_config.hpp"

namespace bagnold::hard {

// automatic: the engine's default (AdaptiveCalendar); the others force one calendar at every size.
enum class CalendarKind { automatic, heap, buckets, boost };
// "auto", "heap", "buckets", "boost"; parse_calendar_kind returns false for any other name.
const char* calendar_name(CalendarKind kind);
bool parse_calendar_kind(const std::string& name, CalendarKind& kind);
// The calendar the engine runs on for n particles: "heap" or "buckets" for automatic, else as named.
const char* calendar_used(CalendarKind kind, std::size_t n);

struct HardBenchSpec {
  int dimension = 3;
  std::size_t N = 4000;
  double nu = 0.45;
  double e = 1.0;
  double shear_rate = 0.0;   // > 0: Lees-Edwards shear (then e < 1 uses the TC model)
  double tc_duration = 1e-6; // the TC model's t_c when e < 1 (far below the mean free time)
  double collisions_per_particle = 250.0;
  std::optional<double> shell;            // neighbour-list shell (no shear); unset: the engine's (HardEngineConfig)
  std::optional<double> reorder_interval; // collisions per particle between re-sorts; unset: the engine's
  // The engine's calendar (all pop the same events).
  CalendarKind calendar = CalendarKind::automatic;
  long windows = 1; // timed windows of collisions_per_particle each, one after the other
  std::uint64_t seed = 1;
};

struct HardBenchResult {
  std::uint64_t collisions = 0;
  std::uint64_t events = 0; // collisions, cell crossings, stale predictions, stencil shifts, samples
  std::uint64_t stale = 0, list_rebuilds = 0, cell_crossings = 0; // of the events
  double seconds = 0.0;
  double collisions_per_second = 0.0;
  double events_per_second = 0.0;
  double cpu_seconds = 0.0; // the thread's CPU time over the timed event loop
  double cpu_collisions_per_second = 0.0;
  double cpu_events_per_second = 0.0;
  double bytes_per_particle = 0.0; // engine state (not counting the caller's particle set)
  double shell = 0.0;              // the neighbour-list shell used, in largest diameters (0: cells)
  bool collapsed = false;
};

// One result per timed window, in order (a window that collapsed ends the list).
std::vector<HardBenchResult> bench_hard(const HardBenchSpec& spec);

// How the cost per collision scales with N (`bagnold bench hard --scaling`): an engine of every size in
// `sizes` is set up and warmed up (spec with N replaced), then they are timed in turns, window 1 of every
// size, then window 2, ... (smallest first in odd windows, largest first in even ones), so that a slow
// spell of a shared machine falls on all sizes alike. Every window has the same number of collisions:
// collisions_per_particle per particle at the largest size, proportionally more per particle at the
// smaller ones. A size whose state collapsed is not timed again.
struct HardScalingWindow {
  std::size_t N;
  double collisions_per_particle;
  long window; // 1, 2, ...
  HardBenchResult result;
};
std::vector<HardScalingWindow> bench_hard_scaling(const HardBenchSpec& spec, const std::vector<std::size_t>& sizes);

} // namespace bagnold::hard
