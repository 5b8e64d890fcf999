#pragma once
// The soft engine's throughput on a standard sheared state (`bagnold bench soft`): particle-steps per
// second = N x steps / wall time of the stepping loop, after an untimed warm-up; and the same per
// second of the thread's CPU time (CLOCK_THREAD_CPUTIME_ID), which other work on a shared machine
// does not disturb.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace bagnold::soft {

struct BenchSpec {
  int dimension = 3;
  std::size_t N = 2000;
  double nu = 0.55;
  double kstar = 1e5;
  double e = 0.7;
  double mu = 0.5;
  double ks_over_k = 2.0 / 7.0;
  double dt_fraction = 0.02;
  double skin = 0.2;
  long steps = 2000;
  long warmup_steps = 500;
  long windows = 1; // timed windows of `steps` steps, one after the other on the same engine
  std::uint64_t seed = 1;
};

struct BenchResult {
  double seconds;
  double particle_steps_per_second;
  double cpu_seconds;                   // the thread's CPU time over the stepping loop
  double cpu_particle_steps_per_second; // N x steps / cpu_seconds
  double pairs_per_particle;            // neighbour-list pairs per particle
  double contacts_per_particle;         // touching pairs per particle at the end
  std::size_t list_builds;              // during the timed steps
  double bytes_per_particle;            // engine state, neighbour list included
};

// One result per timed window, in order.
std::vector<BenchResult> bench_soft(const BenchSpec& spec);

// How the cost per particle-step scales with N (`bagnold bench soft --scaling`): an engine of every
// size in `sizes` is set up and warmed up (spec with N replaced), then they are timed in turns, window 1
// of every size, then window 2, ... (smallest first in odd windows, largest first in even ones), so that
// a slow spell of a shared machine falls on all sizes alike. Every window has the same particle-steps:
// spec.steps steps at the largest size, proportionally more at the smaller ones (rounded up).
struct ScalingWindow {
  std::size_t N;
  long steps;
  long window; // 1, 2, ...
  BenchResult result;
};
std::vector<ScalingWindow> bench_soft_scaling(const BenchSpec& spec, const std::vector<std::size_t>& sizes);

} // namespace bagnold::soft
