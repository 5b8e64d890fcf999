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

} // namespace bagnold::soft
